# A C user without VTK (install.consumer): find_package(... COMPONENTS core) gives
# ProjectedHexahedra::phx and ::phx_gl and loads no VTK; the version file refuses another
# minor version (SameMinorVersion). Builds consumer/phx_classify.c. -DPHX_CONSUMER_DIR=...
cmake_minimum_required(VERSION 3.16)
project(PhxCoreOnly LANGUAGES C)

find_package(ProjectedHexahedra 0.1 REQUIRED COMPONENTS core)
foreach(t VTK::CommonCore ProjectedHexahedra::RenderingProjectedHexahedra)
  if(TARGET ${t})
    message(FATAL_ERROR "FAIL: COMPONENTS core defined ${t}")
  endif()
endforeach()
add_executable(phx_classify ${PHX_CONSUMER_DIR}/phx_classify.c)
set_target_properties(phx_classify PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(phx_classify PRIVATE ProjectedHexahedra::phx ProjectedHexahedra::phx_gl)

# 0.1 is installed: a request for 0.2 (or 0.0) must not find it.
foreach(v 0.2 0.0)
  find_package(ProjectedHexahedra ${v} QUIET COMPONENTS core)
  if(ProjectedHexahedra_FOUND)
    message(FATAL_ERROR "FAIL: find_package(ProjectedHexahedra ${v}) accepted ${ProjectedHexahedra_VERSION}")
  endif()
endforeach()
