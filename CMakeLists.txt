cmake_minimum_required(VERSION 3.16)
# C and CXX: the tools link VTK, whose config looks for MPI C (DESIGN.md, "CMake pitfalls").
project(ProjectedHexahedra VERSION 0.1 LANGUAGES C CXX)

option(PHX_SANITIZE "Build the core and its tests with ASan and UBSan" OFF)
option(PHX_WITH_VTK "Build the phx tool's VTK file readers" ON)
option(PHX_FUZZ "Build the libFuzzer target (needs clang)" OFF)
option(PHX_FUZZ_IO "With PHX_FUZZ: also fuzz the phx tool's file loader (links VTK's readers)" ON)
option(PHX_WITH_VTK_MODULE "Build the VTK module (the mapper, its Python wrapping and tests)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

set(PHX_WARNINGS -Wall -Wextra -Werror)
if(PHX_SANITIZE)
  set(PHX_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${PHX_SANITIZE_FLAGS})
  add_link_options(${PHX_SANITIZE_FLAGS})
endif()

if(PHX_FUZZ)
  # Coverage instrumentation of everything the fuzzer explores (the core, not only the
  # entry point), so that libFuzzer is guided by the core's branches.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

enable_testing()
include(CTest)

# Installed binaries keep the run path of every library linked from outside the system
# folders (a VTK in its own prefix); libraries of this project add their own $ORIGIN paths.
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)

add_subdirectory(Module/core)
# OSMesa (libosmesa6-dev): the headless context of the phx tool and the GL tests. Required
# here; Module/gl only builds phx_gl_osmesa when it is found, for outside projects that
# build the VTK module alone.
find_library(PHX_OSMESA OSMesa REQUIRED)
add_subdirectory(Module/gl)
if(PHX_WITH_VTK)
  # Image formats of the tools (found here so that the tests see the imported targets).
  find_package(OpenEXR CONFIG REQUIRED)
  find_package(PNG REQUIRED)
  include(cmake/phx_vtk_find.cmake)
  add_subdirectory(tools)
  add_subdirectory(Testing/Tools)
  if(PHX_WITH_VTK_MODULE)
    include(cmake/phx_vtk_module.cmake)
    include(cmake/phx_paraview_plugin.cmake)
    if(BUILD_TESTING)
      # After the plugin: the install test checks that it is installed too.
      add_subdirectory(Testing/Install)
    endif()
  endif()
elseif(PHX_FUZZ AND PHX_FUZZ_IO)
  # The fuzz tree (PHX_WITH_VTK=OFF: no tool, no module) still builds the file loader,
  # phx_vtkio, for the loader's fuzz targets (Testing/Core). VTK's IO components only.
  set(PHX_WITH_VTK_MODULE OFF)
  include(cmake/phx_vtk_find.cmake)
  include(tools/vtkio.cmake)
endif()
add_subdirectory(Testing/Core)
add_subdirectory(Testing/GL)
add_subdirectory(Testing/Benchmarks)
# Last: the package config needs to know what was built.
include(cmake/phx_install.cmake)
