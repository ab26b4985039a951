# The install's CMake package: P/lib/cmake/ProjectedHexahedra/ProjectedHexahedraConfig.cmake
# and its version file, so that an outside project only calls
# find_package(ProjectedHexahedra REQUIRED) (Testing/Install). Included last from the
# top level: it needs to know whether the VTK module was built.
#
# What is installed into that folder:
#   ProjectedHexahedra-core-targets.cmake   phx, phx_gl (export set ProjectedHexahedraCore,
#                                           from Module/core and Module/gl)
#   RenderingProjectedHexahedra-*.cmake     the VTK module's targets, module properties and
#                                           find_package calls, all written by VTK's
#                                           vtk_module_build and
#                                           vtk_module_export_find_packages
#                                           (cmake/phx_vtk_module.cmake)
include(CMakePackageConfigHelpers)
set(PHX_CMAKE_DESTINATION lib/cmake/ProjectedHexahedra)

install(EXPORT ProjectedHexahedraCore
  NAMESPACE ProjectedHexahedra::
  FILE ProjectedHexahedra-core-targets.cmake
  DESTINATION ${PHX_CMAKE_DESTINATION})

# The config's substitutions: the VTK module's component and the VTK it was built with.
if(TARGET ProjectedHexahedra::RenderingProjectedHexahedra)
  set(PHX_INSTALL_VTK_COMPONENTS RenderingProjectedHexahedra)
  set(PHX_INSTALL_VTK_PACKAGE ${PHX_VTK_PACKAGE})
else()
  set(PHX_INSTALL_VTK_COMPONENTS)
endif()
# Written under CMakeFiles: they describe the install, not the build tree.
set(phx_config_dir ${CMAKE_BINARY_DIR}/CMakeFiles/phx_install)
configure_package_config_file(
  ${CMAKE_CURRENT_LIST_DIR}/ProjectedHexahedraConfig.cmake.in
  ${phx_config_dir}/ProjectedHexahedraConfig.cmake
  INSTALL_DESTINATION ${PHX_CMAKE_DESTINATION})
# SameMinorVersion: before 1.0 a minor release may change the C structs and the module's
# ABI, so an installed 0.1.x satisfies find_package(ProjectedHexahedra 0.1) and an
# installed 0.2 does not (SameMajorVersion would accept it).
write_basic_package_version_file(
  ${phx_config_dir}/ProjectedHexahedraConfigVersion.cmake
  VERSION ${PROJECT_VERSION}
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${phx_config_dir}/ProjectedHexahedraConfig.cmake
  ${phx_config_dir}/ProjectedHexahedraConfigVersion.cmake
  DESTINATION ${PHX_CMAKE_DESTINATION})

# One licence for everything installed (core, compositor, module, plugin, phx), in the
# folder where vtk_module_build puts module licences (its LICENSE_DESTINATION). Not through
# vtk.module's LICENSE_FILES: VTK 9.1 rejects that keyword.
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION share/licenses/ProjectedHexahedra)
