# An outside project built against an installed Projected Hexahedra (the test
# install.consumer, Testing/Install/CMakeLists.txt): what a user's CMakeLists.txt needs.
# The lines between the README markers are the README's CMake example (readme.cmake).
cmake_minimum_required(VERSION 3.16)
# C and CXX: VTK's config looks for MPI C.
project(PhxConsumer LANGUAGES C CXX)

# README-BEGIN
# Finds the VTK it was built against too: no VTK_DIR needed.
find_package(ProjectedHexahedra REQUIRED)
add_executable(phx_consumer phx_consumer.cxx)
# VTK::RenderingOpenGL2 and its autoinit give the render window its OpenGL class.
target_link_libraries(phx_consumer PRIVATE ProjectedHexahedra::RenderingProjectedHexahedra
  VTK::RenderingOpenGL2)
vtk_module_autoinit(TARGETS phx_consumer
  MODULES ProjectedHexahedra::RenderingProjectedHexahedra VTK::RenderingOpenGL2)
# README-END
# (The mapper's own factory registers itself on first use, so listing its module in
# vtk_module_autoinit is VTK's habit, not a need: New() gives the OpenGL class without it.)

# The C targets, no VTK: classify a cell with the core, link the compositor.
add_executable(phx_classify phx_classify.c)
set_target_properties(phx_classify PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(phx_classify PRIVATE ProjectedHexahedra::phx ProjectedHexahedra::phx_gl)
