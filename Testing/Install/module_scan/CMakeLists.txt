# An outside project that builds the VTK module from Module/vtk.module alone, as a VTK or
# ParaView superbuild would (install.module_scan): proves that Module/CMakeLists.txt makes
# or finds all it needs (the core, the compositor, OpenEXR) without this repository's
# top level. -DPHX_MODULE_DIR=<repo>/Module -DVTK_DIR=<the VTK to build against>.
cmake_minimum_required(VERSION 3.16)
# C and CXX: VTK's config looks for MPI C; the core is C.
project(PhxModuleScan LANGUAGES C CXX)

# vtk_module_build's default destinations come from GNUInstallDirs.
include(GNUInstallDirs)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonExecutionModel CommonDataModel
  CommonMisc RenderingCore RenderingVolume RenderingOpenGL2 IOImage)
vtk_module_scan(
  MODULE_FILES ${PHX_MODULE_DIR}/vtk.module
  REQUEST_MODULES ProjectedHexahedra::RenderingProjectedHexahedra
  PROVIDES_MODULES modules)
set(BUILD_SHARED_LIBS ON)
vtk_module_build(MODULES ${modules} INSTALL_HEADERS OFF TEST_DIRECTORY_NAME NONE)
