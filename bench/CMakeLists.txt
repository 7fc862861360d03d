# Benchmarks: never part of ctest. Built with -O3 -DNDEBUG (make bench).
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE ffplan::verify)
target_compile_options(bench_core PRIVATE -O3 -DNDEBUG)
