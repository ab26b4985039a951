# phx: the command-line tool. Grid files come through VTK's readers (IO only, no
# rendering), in the phx_vtkio library defined by vtkio.cmake.
include(${CMAKE_CURRENT_SOURCE_DIR}/vtkio.cmake)

# phx_image: float images (EXR via OpenEXRCore, PFM, NPY, PNG via libpng), display mapping
# and comparison, for phx render / phx compare. Plain C, no VTK.
add_library(phx_image STATIC phx_image.c)
target_include_directories(phx_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(phx_image PRIVATE ${PHX_WARNINGS})
target_compile_definitions(phx_image PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(phx_image PUBLIC phx PRIVATE OpenEXR::OpenEXRCore PNG::PNG)

# cJSON (libcjson-dev) reads transfer-function presets.
find_package(cJSON REQUIRED CONFIG)
add_executable(phx_cli phx.c cli.c tf_json.c gpu.c)
target_compile_options(phx_cli PRIVATE ${PHX_WARNINGS})
target_compile_definitions(phx_cli PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(phx_cli PRIVATE phx phx_gl_osmesa phx_vtkio phx_image cjson)
set_target_properties(phx_cli PROPERTIES OUTPUT_NAME phx LINKER_LANGUAGE CXX
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# P/bin/phx. It links VTK's shared libraries only (its own libraries are static): they
# are found in the system folders, or through the run path that
# CMAKE_INSTALL_RPATH_USE_LINK_PATH keeps for a VTK elsewhere (top-level CMakeLists.txt).
install(TARGETS phx_cli RUNTIME DESTINATION bin)
