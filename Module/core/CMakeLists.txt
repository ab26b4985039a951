# The C core: static library phx, no VTK and no GL.
add_library(phx STATIC
  predicates.c
  view.c
  classify.c
  fans.c
  tets.c
  batch.c
  random.c
  gen.c
  raycast.c
  tf.c
  frame.c
  convex.c
  sort.c
  status.c
  counts.c
  kd.c
  memory.c)
target_include_directories(phx PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/ProjectedHexahedra>)
target_compile_options(phx PRIVATE ${PHX_WARNINGS})
# C99 plus POSIX threads; -D_POSIX_C_SOURCE keeps -std=c99 strict elsewhere.
target_compile_definitions(phx PRIVATE _POSIX_C_SOURCE=200809L)
find_package(Threads REQUIRED)
find_library(PHX_LIBM m)
target_link_libraries(phx PUBLIC Threads::Threads)
if(PHX_LIBM)
  # By name, not the path found here, so that the installed target is not tied to it.
  target_link_libraries(phx PUBLIC m)
endif()
set_target_properties(phx PROPERTIES POSITION_INDEPENDENT_CODE ON)
# two_sum in the exact predicates and the sign filter need every operation rounded once;
# the ray caster, so that a shared point gets bitwise the same ray coordinates everywhere.
set_source_files_properties(predicates.c classify.c fans.c raycast.c PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")

# Installed for C users without VTK as ProjectedHexahedra::phx (cmake/phx_install.cmake
# writes the package config). phx.h includes phx_ref.h and phx_sort.h, so all three are
# public; phx_internal.h stays private.
install(TARGETS phx EXPORT ProjectedHexahedraCore ARCHIVE DESTINATION lib)
install(FILES phx.h phx_ref.h phx_sort.h DESTINATION include/ProjectedHexahedra)
