# Core tests: one plain C executable, checks always on (its own CHECK macro, not assert).
add_library(phx_check STATIC check.c)
target_include_directories(phx_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(phx_check PUBLIC phx)
target_compile_options(phx_check PRIVATE ${PHX_WARNINGS})

add_executable(test_core test_core.c)
target_link_libraries(test_core PRIVATE phx_check)
target_compile_options(test_core PRIVATE ${PHX_WARNINGS})
target_compile_definitions(test_core PRIVATE _POSIX_C_SOURCE=200809L)
# test_core also reaches one internal hook (phx_filter_select) through phx_internal.h.
target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR}/Module/core)

# Each section is its own CTest test. Under the sanitizers the random sections run on fewer
# cells (the full 10^6 per mode runs in the plain build).
if(PHX_SANITIZE)
  set(PHX_CELLS 100000)
else()
  set(PHX_CELLS 1000000)
endif()
foreach(section predicates random cases extremes views tets badinput batch filters counts frame centres centre_ties regions eyeplane)
  add_test(NAME core.${section} COMMAND test_core ${section} --cells ${PHX_CELLS})
endforeach()
# Auto thickness: the fans' error bound against the reference on random cells and on the
# combustor's real cells (shared/data, see its README).
add_test(NAME core.auto COMMAND test_core auto --cells ${PHX_CELLS}
         --data ${PROJECT_SOURCE_DIR}/../shared/data)

# libFuzzer (clang): the fuzz build (`make test` configures it with PHX_FUZZ=ON and
# PHX_SANITIZE=ON) runs it for PHX_FUZZ_SECONDS; new inputs go to the build tree, the
# seeds in fuzz_corpus/ are only read.
# The reference ray caster and the built-in grids (issue 3): analytic chords, slabs in
# order, face models, multiblock, degenerate cells, eyes on grid vertices, edges and faces,
# bad input.
add_executable(test_ref test_ref.c)
target_link_libraries(test_ref PRIVATE phx_check)
target_compile_options(test_ref PRIVATE ${PHX_WARNINGS})
target_compile_definitions(test_ref PRIVATE _POSIX_C_SOURCE=200809L)
if(PHX_SANITIZE)
  set(PHX_REF_ARGS --quick)
else()
  set(PHX_REF_ARGS)
endif()
foreach(section chord slabs faces multiblock degenerate eye badinput)
  add_test(NAME ref.${section} COMMAND test_ref ${section} ${PHX_REF_ARGS})
endforeach()

# The visibility order (sort.c, MPVO) against the reference ray caster's per-ray cell order.
add_executable(test_sort test_sort.c)
target_link_libraries(test_sort PRIVATE phx_check)
target_compile_options(test_sort PRIVATE ${PHX_WARNINGS})
target_compile_definitions(test_sort PRIVATE _POSIX_C_SOURCE=200809L)
if(PHX_SANITIZE)
  set(PHX_SORT_ARGS --quick)
else()
  set(PHX_SORT_ARGS)
endif()
foreach(section convex curved centroid tangled layers exact threads badinput multiblock abuffer boundary speed degenerate)
  add_test(NAME sort.${section} COMMAND test_sort ${section} ${PHX_SORT_ARGS})
endforeach()

if(PHX_FUZZ)
  set(PHX_FUZZ_SECONDS 60 CACHE STRING "Seconds the fuzz test runs")
  add_executable(fuzz_classify fuzz_classify.c)
  target_link_libraries(fuzz_classify PRIVATE phx_check)
  target_compile_options(fuzz_classify PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_classify PRIVATE -fsanitize=fuzzer)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_work)
  add_test(NAME core.fuzz
    COMMAND fuzz_classify -max_total_time=${PHX_FUZZ_SECONDS} -seed=1 -print_final_stats=1
            ${CMAKE_CURRENT_BINARY_DIR}/fuzz_work ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_corpus)
  # The visibility order and the GPU frame on small untrusted grids. Seeds are whole grids
  # of each kind (fuzz_sort_corpus, only read), and -len_control=0 lets inputs take every
  # length up to max_len at once: libFuzzer's default grows the length from a few bytes,
  # which kept every grid's coordinates at their lattice defaults.
  add_executable(fuzz_sort fuzz_sort.c)
  target_link_libraries(fuzz_sort PRIVATE phx_check)
  target_compile_options(fuzz_sort PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_sort PRIVATE -fsanitize=fuzzer)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fuzz_sort_work)
  add_test(NAME core.fuzz_sort
    COMMAND fuzz_sort -max_total_time=${PHX_FUZZ_SECONDS} -seed=1 -print_final_stats=1
            -max_len=4096 -len_control=0 ${CMAKE_CURRENT_BINARY_DIR}/fuzz_sort_work
            ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_sort_corpus)
endif()

# The phx tool's file loader (phx_vtkio, with VTK's readers) on untrusted files: one
# libFuzzer target (Testing/Tools/fuzz_io.cxx), one test per format, io.fuzz.FORMAT, each
# PHX_FUZZ_IO_SECONDS long. Seeds are small valid files written by VTK's and ParaView's
# writers and by hand for PLOT3D (Testing/Tools/fuzz_io_seeds.py, the fixture test
# io.fuzz_seeds); Testing/Tools/fuzz_io_corpus/FORMAT holds the inputs that found bugs,
# read as seeds too. -close_fd_mask=2: the loader sends file descriptor 2 to a temporary
# file during each read (phx_io.cxx's StderrCapture), where a sanitizer report would be
# lost, so libFuzzer prints to its own copy of stderr and the sanitizers to log_path
# files, printed after a failed run. VTK's own code is not instrumented; see lsan.supp.
# -timeout=60: an input that runs a minute is a hang (VTK's legacy METADATA parser had
# one), reported with its input rather than left to the test's own time limit.
if(PHX_FUZZ AND PHX_FUZZ_IO AND TARGET phx_vtkio)
  set(PHX_FUZZ_IO_SECONDS 15 CACHE STRING "Seconds each format's loader fuzz test runs")
  find_package(ZLIB REQUIRED)
  add_executable(fuzz_io ${PROJECT_SOURCE_DIR}/Testing/Tools/fuzz_io.cxx)
  target_link_libraries(fuzz_io PRIVATE phx_vtkio ZLIB::ZLIB)
  target_compile_options(fuzz_io PRIVATE -fsanitize=fuzzer ${PHX_WARNINGS})
  target_link_options(fuzz_io PRIVATE -fsanitize=fuzzer)
  set(_phx_io_seeds ${CMAKE_CURRENT_BINARY_DIR}/fuzz_io_seeds)
  add_test(NAME io.fuzz_seeds
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/Testing/Tools/fuzz_io_seeds.py ${_phx_io_seeds})
  set_tests_properties(io.fuzz_seeds PROPERTIES FIXTURES_SETUP phx_fuzz_io_seeds TIMEOUT 120)
  foreach(_phx_f xyz xyzq p3d vts vtk cgns)
    set(_phx_work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_io_work/${_phx_f})
    file(MAKE_DIRECTORY ${_phx_work})
    set(_phx_found ${PROJECT_SOURCE_DIR}/Testing/Tools/fuzz_io_corpus/${_phx_f})
    if(NOT IS_DIRECTORY ${_phx_found})
      set(_phx_found)
    endif()
    add_test(NAME io.fuzz.${_phx_f}
      COMMAND sh -c "rm -f sanitizer.*; \"$0\" \"$@\"; rc=$?; cat sanitizer.* 2>/dev/null; exit $rc"
              $<TARGET_FILE:fuzz_io> -max_total_time=${PHX_FUZZ_IO_SECONDS} -seed=1 -timeout=60
              -print_final_stats=1 -close_fd_mask=2 -max_len=20000 -rss_limit_mb=4096
              ${_phx_work} ${_phx_io_seeds}/${_phx_f} ${_phx_found}
      WORKING_DIRECTORY ${_phx_work})
    set_tests_properties(io.fuzz.${_phx_f} PROPERTIES FIXTURES_REQUIRED phx_fuzz_io_seeds
      TIMEOUT 600 ENVIRONMENT
      "PHX_FUZZ_IO_FORMAT=${_phx_f};ASAN_OPTIONS=log_path=sanitizer:detect_leaks=1;UBSAN_OPTIONS=log_path=sanitizer:print_stacktrace=1;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/Testing/Tools/lsan.supp")
  endforeach()
endif()
