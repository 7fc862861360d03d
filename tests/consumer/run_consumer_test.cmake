# cmake -P script run by ctest: install the build tree into a scratch prefix, configure and build
# tests/consumer against it with find_package(ffplan CONFIG REQUIRED), and run the result.
# Inputs (-D): FFPLAN_BUILD_DIR, FFPLAN_PREFIX, CONSUMER_SOURCE_DIR, CONSUMER_BINARY_DIR,
# CONSUMER_GENERATOR, CONSUMER_CXX_COMPILER, CONSUMER_BUILD_TYPE, CONSUMER_WITH_VERIFY.
foreach(v FFPLAN_BUILD_DIR FFPLAN_PREFIX CONSUMER_SOURCE_DIR CONSUMER_BINARY_DIR CONSUMER_GENERATOR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_consumer_test.cmake: ${v} is not set")
  endif()
endforeach()
if(DEFINED CONSUMER_WITH_VERIFY AND NOT CONSUMER_WITH_VERIFY)
  message(STATUS "ffplan was configured without ffplan::verify: the consumer needs it; nothing to test")
  return()
endif()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "[${what}]\n${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (exit ${rc})")
  endif()
endfunction()

# Fresh prefix and consumer build every time.
file(REMOVE_RECURSE "${FFPLAN_PREFIX}" "${CONSUMER_BINARY_DIR}")

run("install" ${CMAKE_COMMAND} --install "${FFPLAN_BUILD_DIR}" --prefix "${FFPLAN_PREFIX}")
if(NOT EXISTS "${FFPLAN_PREFIX}/include/ffplan/ffplan.hpp")
  message(FATAL_ERROR "the install did not put ffplan/ffplan.hpp under ${FFPLAN_PREFIX}/include")
endif()

set(cfg -S "${CONSUMER_SOURCE_DIR}" -B "${CONSUMER_BINARY_DIR}" -G "${CONSUMER_GENERATOR}"
        "-DCMAKE_PREFIX_PATH=${FFPLAN_PREFIX}" "-DFFPLAN_EXPECTED_PREFIX=${FFPLAN_PREFIX}"
        -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
if(CONSUMER_CXX_COMPILER)
  list(APPEND cfg "-DCMAKE_CXX_COMPILER=${CONSUMER_CXX_COMPILER}")
endif()
if(CONSUMER_BUILD_TYPE)
  list(APPEND cfg "-DCMAKE_BUILD_TYPE=${CONSUMER_BUILD_TYPE}")
endif()
run("configure consumer" ${CMAKE_COMMAND} ${cfg})
run("build consumer" ${CMAKE_COMMAND} --build "${CONSUMER_BINARY_DIR}" -j 2)
run("run consumer" "${CONSUMER_BINARY_DIR}/consumer")
