# The ParaView plugin ProjectedHexahedra (Plugin/), when the VTK is ParaView's: the plugin
# links the mapper module built by cmake/phx_vtk_module.cmake, so both must use the same
# VTK. Against another VTK (Debian's 9.1) the plugin is not built.
# ParaView 5.11's SDK: paraview-dev (DESIGN.md, "ParaView plugin").
option(PHX_WITH_PARAVIEW_PLUGIN "Build the ParaView plugin (needs ParaView's VTK)" ON)
if(NOT PHX_WITH_PARAVIEW_PLUGIN)
  return()
endif()
if(NOT VTK_DIR MATCHES "paraview")
  message(STATUS "Projected Hexahedra: VTK is not ParaView's (${VTK_DIR}): no ParaView plugin")
  return()
endif()
find_package(ParaView CONFIG COMPONENTS RemotingViews)
if(NOT ParaView_FOUND)
  message(WARNING "ParaView's SDK (paraview-dev) not found: the plugin is not built")
  return()
endif()
message(STATUS "Projected Hexahedra: ParaView ${ParaView_VERSION} plugin")

# lib/paraview-5.11/plugins/ProjectedHexahedra/ProjectedHexahedra.so (build and install),
# and lib/paraview-5.11/plugins/ProjectedHexahedra.xml, a plugin configuration file that
# PV_PLUGIN_CONFIG_FILE can name to load it at start-up.
include(GNUInstallDirs)
set(PHX_PLUGIN_SUBDIR "paraview-${ParaView_VERSION_MAJOR}.${ParaView_VERSION_MINOR}/plugins")
paraview_plugin_scan(
  PLUGIN_FILES "${PROJECT_SOURCE_DIR}/Plugin/paraview.plugin"
  PROVIDES_PLUGINS phx_plugins
  ENABLE_BY_DEFAULT ON
  HIDE_PLUGINS_FROM_CACHE ON)
# Shared: ParaView loads plugins at run time.
set(BUILD_SHARED_LIBS ON)
paraview_plugin_build(
  PLUGINS ${phx_plugins}
  TARGET ProjectedHexahedraPlugins
  LIBRARY_DESTINATION lib
  RUNTIME_DESTINATION bin
  LIBRARY_SUBDIRECTORY "${PHX_PLUGIN_SUBDIR}"
  PLUGINS_FILE_NAME ProjectedHexahedra.xml
  ADD_INSTALL_RPATHS ON
  INSTALL_HEADERS OFF
  DISABLE_XML_DOCUMENTATION ON)
unset(BUILD_SHARED_LIBS)
set(PHX_PLUGIN_DIR "${CMAKE_BINARY_DIR}/lib/${PHX_PLUGIN_SUBDIR}/ProjectedHexahedra")
set(PHX_PLUGIN_FILE "${PHX_PLUGIN_DIR}/ProjectedHexahedra.so")

if(BUILD_TESTING)
  add_subdirectory(Testing/ParaView)
endif()
