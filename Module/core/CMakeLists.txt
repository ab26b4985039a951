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
  counts.c)
target_include_directories(phx PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_compile_options(phx PRIVATE ${PHX_WARNINGS})
# C99 plus POSIX threads; -D_POSIX_C_SOURCE keeps -std=c99 strict elsewhere.
target_compile_definitions(phx PRIVATE _POSIX_C_SOURCE=200809L)
find_package(Threads REQUIRED)
find_library(PHX_LIBM m)
target_link_libraries(phx PUBLIC Threads::Threads $<$<BOOL:${PHX_LIBM}>:${PHX_LIBM}>)
set_target_properties(phx PROPERTIES POSITION_INDEPENDENT_CODE ON)
# two_sum in the exact predicates and the sign filter need every operation rounded once;
# the ray caster, so that a shared point gets bitwise the same ray coordinates everywhere.
set_source_files_properties(predicates.c classify.c fans.c raycast.c PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
