# phx: the command-line tool. Grid files come through VTK's readers (IO only, no
# rendering), in the phx_vtkio library defined by vtkio.cmake.
include(${CMAKE_CURRENT_SOURCE_DIR}/vtkio.cmake)

add_executable(phx phx.c cli.c)
target_compile_options(phx PRIVATE ${PHX_WARNINGS})
target_compile_definitions(phx PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(phx PRIVATE phx phx_vtkio)
set_target_properties(phx PROPERTIES LINKER_LANGUAGE CXX
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
