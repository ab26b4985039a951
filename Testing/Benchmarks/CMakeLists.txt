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
