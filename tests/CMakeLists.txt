# ffplan ctest verification suite (Catch2 3 or 2, whichever is installed). Every expected number comes
# from an independent computation (first principles, finite differences, AutoDiff, dense LU, brute-force scans).
# The tests are written against Catch2 2 (<catch2/catch.hpp>, CATCH_CONFIG_MAIN, Approx); with Catch2 3,
# tests/catch2_compat/catch2/catch.hpp maps those onto Catch2 3's headers.
find_package(Catch2 3 CONFIG QUIET)
if(NOT Catch2_FOUND)
  find_package(Catch2 2 CONFIG REQUIRED)
endif()
message(STATUS "ffplan tests: Catch2 ${Catch2_VERSION}")

set(FFPLAN_TEST_WARNINGS -Wall -Wextra)

# One Catch2 main, compiled once and linked into every test executable.
add_library(ffplan_catch2 INTERFACE)
target_link_libraries(ffplan_catch2 INTERFACE Catch2::Catch2)
if(Catch2_VERSION VERSION_GREATER_EQUAL 3)
  target_include_directories(ffplan_catch2 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/catch2_compat)
endif()
add_library(ffplan_catch_main OBJECT cpp/catch_main.cpp)
target_link_libraries(ffplan_catch_main PUBLIC ffplan_catch2)
target_compile_options(ffplan_catch_main PRIVATE ${FFPLAN_TEST_WARNINGS})
if(FFPLAN_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 + ASan: a false -Wmaybe-uninitialized inside libstdc++'s <regex>, used by Catch2's main.
  target_compile_options(ffplan_catch_main PRIVATE -Wno-maybe-uninitialized)
endif()
ffplan_sanitize(ffplan_catch_main)

# ffplan_add_test(<name> [VERIFY] SOURCES <files...>)
function(ffplan_add_test name)
  cmake_parse_arguments(ARG "VERIFY" "" "SOURCES" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} $<TARGET_OBJECTS:ffplan_catch_main>)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
  if(ARG_VERIFY AND TARGET ffplan::verify)
    target_link_libraries(${name} PRIVATE ffplan::verify ffplan_catch2)
    target_compile_definitions(${name} PRIVATE FFPLAN_TEST_HAVE_VERIFY=1)
  else()
    target_link_libraries(${name} PRIVATE ffplan::ffplan ffplan_catch2)
  endif()
  target_compile_options(${name} PRIVATE ${FFPLAN_TEST_WARNINGS})
  ffplan_sanitize(${name})
  add_test(NAME ${name} COMMAND ${name})
  # AddressSanitizer + UBSan make the heavier suites (limits, maneuvers) several times slower.
  if(FFPLAN_SANITIZE)
    set_tests_properties(${name} PROPERTIES LABELS "cpp" TIMEOUT 900)
  else()
    set_tests_properties(${name} PROPERTIES LABELS "cpp" TIMEOUT 300)
  endif()
endfunction()

ffplan_add_test(test_dynamics SOURCES cpp/test_dynamics.cpp)
ffplan_add_test(test_transform SOURCES cpp/test_transform.cpp)
ffplan_add_test(test_planner VERIFY SOURCES cpp/test_planner.cpp)
ffplan_add_test(test_errors VERIFY SOURCES cpp/test_errors.cpp)
ffplan_add_test(test_float VERIFY SOURCES cpp/test_float.cpp)
ffplan_add_test(test_general_transform SOURCES cpp/test_general_transform.cpp)
ffplan_add_test(test_bounded SOURCES cpp/test_bounded.cpp)  # bounded work, counted by FFPLAN_WORK_HOOK
target_compile_definitions(test_general_transform PRIVATE FFPLAN_TEST_SEPARATE_MAIN=1)
# margin: joint ranges in the shape choice by maximum margin (brute-force grids)
ffplan_add_test(test_margin_ranges SOURCES cpp/test_margin_ranges.cpp)
# speed (#15 item 3): the general-mount reachable set against its previous implementation
ffplan_add_test(test_general_reach SOURCES cpp/test_general_reach.cpp)

# Suites that include ffplan/verify.hpp unconditionally (CVODE).
if(TARGET ffplan::verify)
  ffplan_add_test(test_reachability VERIFY SOURCES cpp/test_reachability.cpp)
  ffplan_add_test(test_simulate VERIFY SOURCES cpp/test_simulate.cpp)
  # speed (#15): the reusable verifier (its threads test needs -pthread)
  ffplan_add_test(test_verifier VERIFY SOURCES cpp/test_verifier.cpp)
  find_package(Threads REQUIRED)
  target_link_libraries(test_verifier PRIVATE Threads::Threads)
  ffplan_add_test(test_reach_ends SOURCES cpp/test_reach_ends.cpp)
  ffplan_add_test(test_general_planner VERIFY SOURCES cpp/test_general_planner.cpp)
  ffplan_add_test(test_adversarial VERIFY SOURCES cpp/test_adversarial.cpp)
  ffplan_add_test(test_front_door VERIFY SOURCES cpp/test_front_door.cpp)
  ffplan_add_test(test_limits VERIFY SOURCES cpp/test_limits.cpp)
  ffplan_add_test(test_maneuver VERIFY SOURCES cpp/test_maneuver.cpp)
endif()

# A translation unit without exceptions or RTTI that uses the whole core (its own main).
add_executable(test_noexcept cpp/test_noexcept.cpp)
target_link_libraries(test_noexcept PRIVATE ffplan::ffplan)
target_compile_options(test_noexcept PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Werror)
ffplan_sanitize(test_noexcept)
add_test(NAME test_noexcept COMMAND test_noexcept)
set_tests_properties(test_noexcept PROPERTIES LABELS "cpp" TIMEOUT 60)

# No heap, measured (own main): counting operator new / malloc replacements plus EIGEN_RUNTIME_NO_MALLOC around
# every core entry point. Not under the sanitizers, which replace malloc themselves.
if(NOT FFPLAN_SANITIZE)
  add_executable(test_noalloc cpp/test_noalloc.cpp)
  target_link_libraries(test_noalloc PRIVATE ffplan::ffplan)
  target_compile_definitions(test_noalloc PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(test_noalloc PRIVATE -Wall -Wextra)
  add_test(NAME test_noalloc COMMAND test_noalloc)
  set_tests_properties(test_noalloc PROPERTIES LABELS "cpp" TIMEOUT 120)
endif()

# float is refused at compile time where the tolerances are set for double (general mount, degree-n LP).
get_target_property(_ffplan_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
foreach(_case 0 1 2)
  add_test(NAME test_float_refused_${_case}
    COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only -DFFPLAN_CASE=${_case} -I${PROJECT_SOURCE_DIR}/include
            -I${_ffplan_eigen_inc} ${CMAKE_CURRENT_SOURCE_DIR}/cpp/compile_fail_float.cpp)
  set_tests_properties(test_float_refused_${_case} PROPERTIES LABELS "cpp" PASS_REGULAR_EXPRESSION "static assertion failed: [^\n]*Scalar = double")
endforeach()

# The CMake package as an outside project sees it: install the build tree into a scratch prefix (the
# fixture), then configure, build and run tests/consumer against it: the core alone with SUNDIALS hidden,
# COMPONENTS verify with SUNDIALS, and COMPONENTS verify with SUNDIALS hidden (a clean not-found).
# Nothing is downloaded. Names start with test_install_consumer (make test-asan leaves them out).
set(_ffplan_consumer_args
  -DFFPLAN_PREFIX=${CMAKE_BINARY_DIR}/install-test
  -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
  -DCONSUMER_GENERATOR=${CMAKE_GENERATOR}
  -DCONSUMER_CXX_COMPILER=${CMAKE_CXX_COMPILER}
  -DCONSUMER_BUILD_TYPE=${CMAKE_BUILD_TYPE})
set(_ffplan_consumer_script ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
add_test(NAME test_install_consumer_install
  COMMAND ${CMAKE_COMMAND} -DACTION=install -DFFPLAN_BUILD_DIR=${CMAKE_BINARY_DIR} ${_ffplan_consumer_args}
    -P ${_ffplan_consumer_script})
set_tests_properties(test_install_consumer_install PROPERTIES FIXTURES_SETUP ffplan_install)
set(_ffplan_consumer_modes core)
if(FFPLAN_BUILD_VERIFY)
  list(APPEND _ffplan_consumer_modes verify verify-missing)
  set(_ffplan_hide -DHIDE_DIRS=${SUNDIALS_DIR} -DSUNDIALS_CONFIG_FILE=${SUNDIALS_DIR}/SUNDIALSConfig.cmake)
endif()
foreach(mode IN LISTS _ffplan_consumer_modes)
  string(REPLACE "-" "_" _name "test_install_consumer_${mode}")
  set(_hide "")
  if(NOT mode STREQUAL "verify")
    set(_hide ${_ffplan_hide})
  endif()
  add_test(NAME ${_name}
    COMMAND ${CMAKE_COMMAND} -DACTION=consumer -DCONSUMER_MODE=${mode}
      -DCONSUMER_BINARY_DIR=${CMAKE_BINARY_DIR}/consumer-test-${mode} ${_ffplan_consumer_args} ${_hide}
      -P ${_ffplan_consumer_script})
  set_tests_properties(${_name} PROPERTIES FIXTURES_REQUIRED ffplan_install)
endforeach()
set_tests_properties(test_install_consumer_install test_install_consumer_core
  PROPERTIES LABELS "install" TIMEOUT 300)
if(FFPLAN_BUILD_VERIFY)
  set_tests_properties(test_install_consumer_verify test_install_consumer_verify_missing
    PROPERTIES LABELS "install" TIMEOUT 300)
endif()

# The fuzz entry point without libFuzzer (any compiler): replays the regression corpus and a fixed
# stream of random inputs; under FFPLAN_SANITIZE it runs with ASan + UBSan. (make test-fuzz runs libFuzzer.)
add_executable(fuzz_core_replay fuzz/fuzz_core.cpp)
target_compile_definitions(fuzz_core_replay PRIVATE FFPLAN_FUZZ_STANDALONE=1)
target_link_libraries(fuzz_core_replay PRIVATE ffplan::ffplan)
ffplan_sanitize(fuzz_core_replay)
file(GLOB FFPLAN_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/*)
add_test(NAME fuzz_core_corpus COMMAND fuzz_core_replay ${FFPLAN_FUZZ_CORPUS})
add_test(NAME fuzz_core_random COMMAND fuzz_core_replay)
set_tests_properties(fuzz_core_corpus fuzz_core_random PROPERTIES LABELS "fuzz" TIMEOUT 120)
