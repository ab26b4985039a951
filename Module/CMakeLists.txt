# The VTK module ProjectedHexahedra::RenderingProjectedHexahedra (vtk.module), built by
# vtk_module_build from the top-level CMakeLists.txt, or from any project that scans this
# directory's vtk.module alone (Testing/Install/module_scan proves it): so nothing here may
# rely on a target or variable made only at the top level. The abstract mapper's concrete
# OpenGL class comes through this module's object factory.

# The C core and the GL compositor, when the project scanning this module did not make them.
if(NOT TARGET phx)
  add_subdirectory(core ${CMAKE_CURRENT_BINARY_DIR}/core)
endif()
if(NOT TARGET phx_gl)
  add_subdirectory(gl ${CMAKE_CURRENT_BINARY_DIR}/gl)
endif()
# OpenEXR's C API (libopenexr-dev), recorded by the module system so that the installed
# package finds it again (vtk_module_export_find_packages, cmake/phx_install.cmake).
vtk_module_find_package(CONFIG_MODE PACKAGE OpenEXR)

set(classes
  vtkProjectedHexahedraMapper
  vtkOpenGLProjectedHexahedraMapper)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vtkEXRImageWriter.cxx)
  list(APPEND classes vtkEXRImageWriter)
endif()

vtk_object_factory_declare(
  BASE vtkProjectedHexahedraMapper
  OVERRIDE vtkOpenGLProjectedHexahedraMapper)
vtk_object_factory_configure(
  SOURCE_FILE phx_factory_source
  HEADER_FILE phx_factory_header
  EXPORT_MACRO "VTKRENDERINGPROJECTEDHEXAHEDRA_EXPORT")

vtk_module_add_module(ProjectedHexahedra::RenderingProjectedHexahedra
  CLASSES ${classes}
  SOURCES ${phx_factory_source}
  PRIVATE_HEADERS ${phx_factory_header})
# The C core and the GL compositor (static, position independent) and OpenEXR's C API.
vtk_module_link(ProjectedHexahedra::RenderingProjectedHexahedra
  PRIVATE phx phx_gl OpenEXR::OpenEXRCore ${CMAKE_DL_LIBS})
vtk_module_compile_options(ProjectedHexahedra::RenderingProjectedHexahedra
  PRIVATE -Wall -Wextra)
