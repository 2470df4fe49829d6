# Google Benchmark programs; each runs its peer in the same process and prints ratios.
find_package(benchmark REQUIRED)
add_executable(umwelt_bench_kernels kernels_bench.cpp)
target_link_libraries(umwelt_bench_kernels PRIVATE umwelt::umwelt benchmark::benchmark umwelt_warnings)
add_executable(umwelt_bench_layers layers_bench.cpp)
target_link_libraries(umwelt_bench_layers PRIVATE umwelt::umwelt benchmark::benchmark umwelt_warnings)
