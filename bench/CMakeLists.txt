# Benchmarks: never part of ctest. Built with -O3 -DNDEBUG (make bench).
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE ffplan::verify)
target_compile_options(bench_core PRIVATE -O3 -DNDEBUG)

# Distribution of plan() run time over 1e4 random feasible goals (median, p99, max; BENCHMARKS.md).
add_executable(bench_plan_distribution bench_plan_distribution.cpp)
target_link_libraries(bench_plan_distribution PRIVATE ffplan::ffplan)
target_compile_options(bench_plan_distribution PRIVATE -O3 -DNDEBUG)
