# The ParaView plugin ProjectedHexahedra (ProjectedHexahedra.so): the representation
# "Projected Hexahedra" of structured grids and composites of them (DESIGN.md, "ParaView
# plugin"). Built by paraview_plugin_build from cmake/phx_paraview_plugin.cmake, against
# ParaView 5.11's VTK, so that the mapper module built at the top level is the one reused.
#
# Its one module, ProjectedHexahedra::RemotingProjectedHexahedra
# (Representation/vtk.module), holds the representation class; paraview_add_plugin wraps
# it for the server manager. The mapper module is linked, not rebuilt. No Qt code.
#
# The server-manager XML: the representation proxy, the Extension that lists it among
# the representations of structured grids (StructuredGridRepresentation), and the proxy
# ProjectedHexahedraStatistics. Its properties are shared with the built-in Volume
# representation's, so that the colour map editor drives both.
#
# The Python module projected_hexahedra_paraview (statistics() as a dict) is embedded in
# the plugin: ParaView registers it with its importer in every process that loads the
# plugin (vtkPVPluginTracker), so it imports after LoadPlugin in pvpython, pvbatch and the
# GUI's Python shell, with nothing to install on a Python path.
#
# The information properties of the statistics, on the representation and on the proxy
# ProjectedHexahedraStatistics (which reads them on the server), from one text.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/ProjectedHexahedraStatistics.xml.in" PHX_STATISTICS)
configure_file(ProjectedHexahedra.xml.in "${CMAKE_CURRENT_BINARY_DIR}/ProjectedHexahedra.xml" @ONLY)

paraview_add_plugin(ProjectedHexahedra
  VERSION "${PROJECT_VERSION}"
  REQUIRED_ON_CLIENT
  REQUIRED_ON_SERVER
  MODULES ProjectedHexahedra::RemotingProjectedHexahedra
  MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  MODULE_ARGS TEST_DIRECTORY_NAME NONE
  SERVER_MANAGER_XML "${CMAKE_CURRENT_BINARY_DIR}/ProjectedHexahedra.xml"
  PYTHON_MODULES projected_hexahedra_paraview.py
  XML_DOCUMENTATION OFF)
