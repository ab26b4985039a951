# The ParaView plugin ProjectedHexahedra (ProjectedHexahedra.so): the representation
# "Projected Hexahedra" of structured grids and composites of them (DESIGN.md, "ParaView
# plugin"). Built by paraview_plugin_build from cmake/phx_paraview_plugin.cmake, against
# ParaView 5.11's VTK, so that the mapper module built at the top level is the one reused.
#
# Its one module, ProjectedHexahedra::RemotingProjectedHexahedra
# (Representation/vtk.module), holds the representation class; paraview_add_plugin wraps
# it for the server manager. The mapper module is linked, not rebuilt. No Qt code.
# The server-manager XML: the representation proxy, and one Extension that adds it to each
# representation of the list below (the same text each time, from one template).
# StructuredGridRepresentation is ParaView's for structured grids and composites of them
# (PLOT3D, CGNS); UnstructuredGridRepresentation is its choice for composites with other
# block types, whose structured blocks are drawn (and pure unstructured data, where the
# representation warns that it has nothing to draw).
set(PHX_EXTENSIONS "")
foreach(PHX_EXTENDED IN ITEMS StructuredGridRepresentation UnstructuredGridRepresentation)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/ProjectedHexahedraExtension.xml.in" phx_extension)
  string(CONFIGURE "${phx_extension}" phx_extension @ONLY)
  string(APPEND PHX_EXTENSIONS "${phx_extension}")
endforeach()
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
