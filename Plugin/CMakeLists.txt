# The ParaView plugin ProjectedHexahedra (ProjectedHexahedra.so): the representation
# "Projected Hexahedra" of structured grids and composites of them (DESIGN.md, "ParaView
# plugin"). Built by paraview_plugin_build from cmake/phx_paraview_plugin.cmake, against
# ParaView 5.11's VTK, so that the mapper module built at the top level is the one reused.
#
# Its one module, ProjectedHexahedra::RemotingProjectedHexahedra
# (Representation/vtk.module), holds the representation class; paraview_add_plugin wraps
# it for the server manager. The mapper module is linked, not rebuilt. No Qt code.
# The server-manager XML: the representation proxy, and one Extension that adds it to each
# of ParaView's composite representations below (one template,
# ProjectedHexahedraExtension.xml.in). StructuredGridRepresentation is ParaView's choice for
# structured grids and composites of them (PLOT3D, CGNS), UnstructuredGridRepresentation
# for unstructured grids (where the representation warns that it has nothing to draw) and
# GeometryRepresentation for composites of mixed block types (their structured blocks are
# drawn). The properties are shared with the built-in Volume representation where there is
# one, so that the colour map editor drives both; GeometryRepresentation has none, so they
# are shared with its Surface and the opacity map is exposed from ours.
set(PHX_EXTENSIONS "")
foreach(PHX_EXTENDED IN ITEMS StructuredGridRepresentation UnstructuredGridRepresentation
                              GeometryRepresentation)
  if(PHX_EXTENDED STREQUAL "GeometryRepresentation")
    set(PHX_SHARED SurfaceRepresentation)
    set(PHX_EXPOSED "            <Property name=\"ScalarOpacityFunction\" />\n            <Property name=\"ScalarOpacityUnitDistance\" />\n")
  else()
    set(PHX_SHARED VolumeRepresentation)
    set(PHX_EXPOSED "")
  endif()
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/ProjectedHexahedraExtension.xml.in" phx_extension)
  string(CONFIGURE "${phx_extension}" phx_extension @ONLY)
  string(APPEND PHX_EXTENSIONS "${phx_extension}")
endforeach()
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
  XML_DOCUMENTATION OFF)
