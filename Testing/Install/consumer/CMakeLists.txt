# An outside project built against an installed Projected Hexahedra (the test
# install.consumer, Testing/Install/CMakeLists.txt): what a user's CMakeLists.txt needs.
cmake_minimum_required(VERSION 3.16)
# C and CXX: VTK's config looks for MPI C.
project(PhxConsumer LANGUAGES C CXX)

# Finds the VTK it was built against too (the install's own hint), so no VTK_DIR here.
find_package(ProjectedHexahedra REQUIRED)

# The mapper in a VTK pipeline. VTK::RenderingOpenGL2 and its autoinit give the render
# window its OpenGL class (as for any VTK program). The mapper's own factory registers
# itself on first use, so listing the module in vtk_module_autoinit is VTK's habit, not a
# need (verified: New() still gives the OpenGL class without it).
add_executable(phx_consumer phx_consumer.cxx)
target_link_libraries(phx_consumer PRIVATE ProjectedHexahedra::RenderingProjectedHexahedra
  VTK::RenderingOpenGL2)
vtk_module_autoinit(TARGETS phx_consumer
  MODULES ProjectedHexahedra::RenderingProjectedHexahedra VTK::RenderingOpenGL2)

# The C targets, no VTK: classify a cell with the core, link the compositor.
add_executable(phx_classify phx_classify.c)
set_target_properties(phx_classify PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(phx_classify PRIVATE ProjectedHexahedra::phx ProjectedHexahedra::phx_gl)
