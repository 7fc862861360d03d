# Benchmarks: never part of ctest. Built with -O3 -DNDEBUG (make bench).
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE ffplan::verify)
target_compile_options(bench_core PRIVATE -O3 -DNDEBUG)
target_compile_definitions(bench_core PRIVATE FFPLAN_BENCH_SUNDIALS_DIR="${SUNDIALS_DIR}")  # printed in its header

# Distribution of plan() run time over 1e4 random feasible goals (median, p99, max; BENCHMARKS.md).
add_executable(bench_plan_distribution bench_plan_distribution.cpp)
target_link_libraries(bench_plan_distribution PRIVATE ffplan::ffplan)
target_compile_options(bench_plan_distribution PRIVATE -O3 -DNDEBUG)

# speed (#15): joint_torques() against Pinocchio's RNEA in C++, header-only against the `pin` wheel's headers
# (cmeel prefix given by make bench as FFPLAN_PINOCCHIO_PREFIX; its boost headers are there too). Skipped without.
set(FFPLAN_PINOCCHIO_PREFIX "" CACHE PATH "cmeel prefix of the pin wheel (bench_pinocchio)")
if(FFPLAN_PINOCCHIO_PREFIX AND EXISTS "${FFPLAN_PINOCCHIO_PREFIX}/include/pinocchio/algorithm/rnea.hpp")
  add_executable(bench_pinocchio bench_pinocchio.cpp)
  target_link_libraries(bench_pinocchio PRIVATE ffplan::ffplan)
  target_include_directories(bench_pinocchio SYSTEM PRIVATE "${FFPLAN_PINOCCHIO_PREFIX}/include")
  # the definitions pinocchio::pinocchio_headers carries (pinocchioTargets.cmake)
  target_compile_definitions(bench_pinocchio PRIVATE BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                             BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12)
  target_compile_options(bench_pinocchio PRIVATE -O3 -DNDEBUG)
  message(STATUS "bench_pinocchio: Pinocchio headers in ${FFPLAN_PINOCCHIO_PREFIX}")
else()
  message(STATUS "bench_pinocchio: skipped (no pin wheel; FFPLAN_PINOCCHIO_PREFIX='${FFPLAN_PINOCCHIO_PREFIX}')")
endif()
