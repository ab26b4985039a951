# phx_vtkio: static library that reads structured-grid files with VTK's readers into the
# core's phx_block arrays (tools/phx_io.h, a plain C interface). It links VTK IO modules
# only, never rendering. Included from tools/CMakeLists.txt; needs the core target `phx`.

# VTK_DIR and the Python interpreter are chosen by cmake/phx_vtk_find.cmake (top level).

# IOParallel and IOCGNSReader (through hdf5) make VTK's config look for MPI C and HDF5:
# the Makefile installs their development packages (mpi-default-dev, libhdf5-mpi-dev).

# vtkMultiBlockPLOT3DReader and vtkPlot3DMetaReader live in IOParallel, vtkCGNSReader in
# IOCGNSReader, vtkXMLStructuredGridReader in IOXML, vtkDataSetReader in IOLegacy,
# vtkBase64Utilities in IOCore.
set(PHX_VTK_COMPONENTS CommonCore CommonDataModel CommonExecutionModel IOCore IOXML IOLegacy
  IOParallel IOCGNSReader)
find_package(VTK REQUIRED COMPONENTS ${PHX_VTK_COMPONENTS})
set(PHX_VTK_TARGETS)
foreach(_phx_c IN LISTS PHX_VTK_COMPONENTS)
  list(APPEND PHX_VTK_TARGETS VTK::${_phx_c})
endforeach()

# zlib unpacks .gz files (the CGNS delta wing is stored gzipped).
find_package(ZLIB)

# phx_vtkxml: the .vts reader with expat's reparse deferral off (phx_xml_reader.h), for
# phx_vtkio and the VTK C++ tests. Its interface is VTK's, so VTK::IOXML is public.
add_library(phx_vtkxml STATIC ${CMAKE_CURRENT_LIST_DIR}/phx_xml_reader.cxx
  ${CMAKE_CURRENT_LIST_DIR}/phx_xml_reader.h)
target_include_directories(phx_vtkxml PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_compile_options(phx_vtkxml PRIVATE -Wall -Wextra -Werror)
target_compile_features(phx_vtkxml PRIVATE cxx_std_11)
target_link_libraries(phx_vtkxml PUBLIC VTK::IOXML PRIVATE VTK::IOXMLParser ${CMAKE_DL_LIBS})
set_target_properties(phx_vtkxml PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(phx_vtkio STATIC ${CMAKE_CURRENT_LIST_DIR}/phx_io.cxx ${CMAKE_CURRENT_LIST_DIR}/phx_io.h)
target_include_directories(phx_vtkio PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_compile_options(phx_vtkio PRIVATE -Wall -Wextra -Werror)
target_compile_features(phx_vtkio PRIVATE cxx_std_11)
# VTK stays private: users see only phx_io.h and phx.h.
target_link_libraries(phx_vtkio PUBLIC phx PRIVATE phx_vtkxml ${PHX_VTK_TARGETS})
if(ZLIB_FOUND)
  target_compile_definitions(phx_vtkio PRIVATE PHX_HAVE_ZLIB=1)
  target_link_libraries(phx_vtkio PRIVATE ZLIB::ZLIB)
endif()
set_target_properties(phx_vtkio PROPERTIES POSITION_INDEPENDENT_CODE ON)
vtk_module_autoinit(TARGETS phx_vtkio MODULES ${PHX_VTK_TARGETS})
