# The GL compositor: static library phx_gl (C99). It links no GL library: entry points
# come from the caller's getproc. The shaders are embedded at build time.
# Paths from this directory, not PROJECT_SOURCE_DIR: an outside project that scans
# Module/vtk.module alone adds this directory from Module/CMakeLists.txt.
get_filename_component(phx_root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(PHX_SHADERS ${phx_root}/shaders/fan.vert.glsl ${phx_root}/shaders/fan.frag.glsl
  ${phx_root}/shaders/composite.vert.glsl ${phx_root}/shaders/composite.frag.glsl)
set(PHX_SHADER_NAMES phx_shader_fan_vert phx_shader_fan_frag phx_shader_composite_vert
  phx_shader_composite_frag)
set(PHX_SHADERS_C ${CMAKE_CURRENT_BINARY_DIR}/phx_shaders.c)
# Lists travel to the script joined by '|' (a ';' would split the command line).
string(REPLACE ";" "|" PHX_SHADERS_ARG "${PHX_SHADERS}")
string(REPLACE ";" "|" PHX_SHADER_NAMES_ARG "${PHX_SHADER_NAMES}")
add_custom_command(
  OUTPUT ${PHX_SHADERS_C}
  COMMAND ${CMAKE_COMMAND} -DOUT=${PHX_SHADERS_C} -DNAMES=${PHX_SHADER_NAMES_ARG}
          -DFILES=${PHX_SHADERS_ARG} -P ${phx_root}/cmake/phx_embed.cmake
  DEPENDS ${PHX_SHADERS} ${phx_root}/cmake/phx_embed.cmake
  COMMENT "Embedding shaders" VERBATIM)

find_path(PHX_GLCOREARB_DIR GL/glcorearb.h REQUIRED)
add_library(phx_gl STATIC compositor.c scene.c ${PHX_SHADERS_C})
target_include_directories(phx_gl PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/ProjectedHexahedra> PRIVATE ${PHX_GLCOREARB_DIR})
target_compile_options(phx_gl PRIVATE ${PHX_WARNINGS})
target_compile_definitions(phx_gl PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(phx_gl PUBLIC phx)
set_target_properties(phx_gl PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Installed as ProjectedHexahedra::phx_gl: the compositor (phx_gl.h) and a renderer's
# whole frame on it (phx_gl_scene.h), both used outside this directory.
install(TARGETS phx_gl EXPORT ProjectedHexahedraCore ARCHIVE DESTINATION lib)
install(FILES phx_gl.h phx_gl_scene.h DESTINATION include/ProjectedHexahedra)

# A headless context for the tool and the tests: OSMesa (libosmesa6-dev), required by
# the top level; an outside project that builds only the VTK module does without it.
# Not installed: it serves the phx tool and the tests only.
find_library(PHX_OSMESA OSMesa)
if(PHX_OSMESA)
  add_library(phx_gl_osmesa STATIC osmesa.c)
  target_include_directories(phx_gl_osmesa PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(phx_gl_osmesa PRIVATE ${PHX_WARNINGS})
  target_link_libraries(phx_gl_osmesa PUBLIC phx_gl ${PHX_OSMESA})
endif()
