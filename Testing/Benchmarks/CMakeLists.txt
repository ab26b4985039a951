# Benchmarks: built with the project, run by hand or by `make bench`, never by CTest
# timing assertions.
add_executable(bench_classify bench_classify.c)
target_link_libraries(bench_classify PRIVATE phx)
target_compile_options(bench_classify PRIVATE ${PHX_WARNINGS})
target_compile_definitions(bench_classify PRIVATE _POSIX_C_SOURCE=200809L)

add_executable(bench_ref bench_ref.c)
target_link_libraries(bench_ref PRIVATE phx)
target_compile_options(bench_ref PRIVATE ${PHX_WARNINGS})

add_executable(bench_sort bench_sort.c)
target_link_libraries(bench_sort PRIVATE phx)
target_compile_options(bench_sort PRIVATE ${PHX_WARNINGS})
target_compile_definitions(bench_sort PRIVATE _POSIX_C_SOURCE=200809L)

# bench_scale.py's guards (memory estimate, watchdog, timeout, failures, --max-seconds) on
# grids of a few hundred cells; no timing assertions. Only where the phx tool is built
# (not in the PHX_WITH_VTK=OFF trees).
if(TARGET phx_cli)
  add_test(NAME bench.scale_guards COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_bench_scale.py
                                           $<TARGET_FILE:phx_cli>)
  set_tests_properties(bench.scale_guards PROPERTIES TIMEOUT 300)
endif()

# bench_trade.py (make bench-trade) on a built-in grid of 96 cells: its error measure, its
# placing of auto against the fixed modes' front, and one run's output (the reference run
# again scores 0, hex does not, the mapper's level 1 scores as phx's hex); no timing
# assertions. The mapper's levels need the VTK module and an X server (the CTest run is
# under xvfb-run).
if(TARGET phx_cli AND PHX_WITH_VTK_MODULE)
  add_test(NAME bench.trade COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_bench_trade.py
                                    $<TARGET_FILE:phx_cli> ${PROJECT_BINARY_DIR})
  set_tests_properties(bench.trade PROPERTIES TIMEOUT 300 ENVIRONMENT "PYTHONPATH=${PHX_TEST_PYTHONPATH}")
endif()
