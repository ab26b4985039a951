# ProjectedHexahedra::RemotingProjectedHexahedra: the representation class, built by
# paraview_add_plugin (Plugin/CMakeLists.txt) and wrapped for the server manager.
vtk_module_add_module(ProjectedHexahedra::RemotingProjectedHexahedra
  CLASSES vtkProjectedHexahedraRepresentation vtkProjectedHexahedraStatistics
  SOURCES phxRegions.cxx
  PRIVATE_HEADERS phxRegions.h)
vtk_module_compile_options(ProjectedHexahedra::RemotingProjectedHexahedra
  PRIVATE -Wall -Wextra)
# The core's counting rule (phx_check_block_counts) checks every leaf before it is read.
vtk_module_link(ProjectedHexahedra::RemotingProjectedHexahedra PRIVATE phx)
