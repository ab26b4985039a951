# The VTK module (Module/vtk.module), its Python package `projected_hexahedra` and its
# tests (Testing/Cxx, Testing/Python). VTK was found by cmake/phx_vtk_find.cmake: ParaView 5.11's
# VTK 9.2 by default, or the VTK_DIR given (Debian's 9.1: see tools/vtk91-prefix.sh).
# The module links the core and the compositor statically and privately; they are
# installed in their own export set (Module/core, Module/gl), which C users load without VTK.

vtk_module_scan(
  MODULE_FILES ${PROJECT_SOURCE_DIR}/Module/vtk.module
  REQUEST_MODULES ProjectedHexahedra::RenderingProjectedHexahedra
  PROVIDES_MODULES phx_vtk_modules
  ENABLE_TESTS ${BUILD_TESTING})

# A shared library, as VTK modules are (Python imports it; ParaView loads it).
set(BUILD_SHARED_LIBS ON)
# PACKAGE: not the project's name, which the ParaView plugin's own module build takes.
# It names the files that vtk_module_build installs into lib/cmake/ProjectedHexahedra
# (<PACKAGE>-targets.cmake, <PACKAGE>-vtk-module-properties.cmake), which the package
# config includes (cmake/phx_install.cmake).
set(PHX_VTK_PACKAGE RenderingProjectedHexahedra)
vtk_module_build(
  MODULES ${phx_vtk_modules}
  PACKAGE ${PHX_VTK_PACKAGE}
  INSTALL_EXPORT ProjectedHexahedra
  ARCHIVE_DESTINATION lib
  LIBRARY_DESTINATION lib
  RUNTIME_DESTINATION bin
  CMAKE_DESTINATION lib/cmake/ProjectedHexahedra
  LICENSE_DESTINATION share/licenses/ProjectedHexahedra
  HEADERS_DESTINATION include/ProjectedHexahedra
  TEST_DIRECTORY_NAME NONE)
# The module's vtk_module_find_package calls (OpenEXR), replayed by the package config.
vtk_module_export_find_packages(
  CMAKE_DESTINATION lib/cmake/ProjectedHexahedra
  FILE_NAME ${PHX_VTK_PACKAGE}-vtk-module-find-packages.cmake
  MODULES ${phx_vtk_modules})

# Python: projected_hexahedra/<library>.so under lib/python3/dist-packages of the build
# (DESIGN.md: the default destination differs between the two VTKs, so it is explicit).
set(PHX_PYTHON_DESTINATION lib/python3/dist-packages)
vtk_module_wrap_python(
  MODULES ${phx_vtk_modules}
  TARGET ProjectedHexahedra::Python
  PYTHON_PACKAGE projected_hexahedra
  MODULE_DESTINATION ${PHX_PYTHON_DESTINATION}
  LIBRARY_DESTINATION lib
  BUILD_STATIC OFF
  INSTALL_HEADERS OFF
  INSTALL_EXPORT ProjectedHexahedraPython)
unset(BUILD_SHARED_LIBS)
set(PHX_PYTHON_DIR ${CMAKE_BINARY_DIR}/${PHX_PYTHON_DESTINATION})
# The package's pure-Python part (Module/Python/projected_hexahedra), next to the wrapped
# module in the build and in the install. configure_file reruns CMake when it changes.
set(phx_python_init ${PROJECT_SOURCE_DIR}/Module/Python/projected_hexahedra/__init__.py)
configure_file(${phx_python_init} ${PHX_PYTHON_DIR}/projected_hexahedra/__init__.py COPYONLY)
install(FILES ${phx_python_init} DESTINATION ${PHX_PYTHON_DESTINATION}/projected_hexahedra)

# What the Python tests put on PYTHONPATH: our package, and the VTK's own when it is not
# the system one (Debian's 9.1 unpacked by tools/vtk91-prefix.sh).
set(PHX_EXTRA_PYTHONPATH "" CACHE STRING "Extra PYTHONPATH entries for the Python tests")
set(PHX_TEST_PYTHONPATH ${PHX_PYTHON_DIR})
if(PHX_EXTRA_PYTHONPATH)
  string(APPEND PHX_TEST_PYTHONPATH ":${PHX_EXTRA_PYTHONPATH}")
endif()

if(BUILD_TESTING)
  add_subdirectory(Testing/Cxx)
  if(EXISTS ${PROJECT_SOURCE_DIR}/Testing/Python/CMakeLists.txt)
    add_subdirectory(Testing/Python)
  endif()
endif()
