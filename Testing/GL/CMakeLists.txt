# The GL compositor on OSMesa (no X server) against the reference ray caster.
add_executable(test_gl test_gl.c)
target_link_libraries(test_gl PRIVATE phx_check phx_gl_osmesa)
target_compile_options(test_gl PRIVATE ${PHX_WARNINGS})
target_compile_definitions(test_gl PRIVATE _POSIX_C_SOURCE=200809L)
target_include_directories(test_gl PRIVATE ${PHX_GLCOREARB_DIR})
foreach(section planar warped clip chunks subpixel sums points host keep badinput)
  add_test(NAME gl.${section} COMMAND test_gl ${section})
  set_tests_properties(gl.${section} PROPERTIES TIMEOUT 600)
  if(PHX_SANITIZE)
    set_tests_properties(gl.${section} PROPERTIES ENVIRONMENT
      "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
endforeach()
