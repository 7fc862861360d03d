# cmake -P script run by ctest (tests/CMakeLists.txt), in two steps that share a scratch install prefix:
#   -DACTION=install   install the build tree into FFPLAN_PREFIX (the fixture of the consumer tests)
#   -DACTION=consumer  configure, build and run tests/consumer (CONSUMER_MODE core, verify or verify-missing)
#                      against FFPLAN_PREFIX; with HIDE_DIRS set, inside a private mount namespace
#                      (unshare -m, as root) where a tmpfs covers those directories (SUNDIALS' CMake
#                      package), so that find_package cannot see SUNDIALS. Without root or unshare, SUNDIALS
#                      is hidden with CMAKE_DISABLE_FIND_PACKAGE_SUNDIALS instead (the script says which).
# Inputs (-D): ACTION, FFPLAN_PREFIX, and FFPLAN_BUILD_DIR (install) or CONSUMER_SOURCE_DIR,
# CONSUMER_BINARY_DIR, CONSUMER_GENERATOR, CONSUMER_MODE (consumer); optional CONSUMER_CXX_COMPILER,
# CONSUMER_BUILD_TYPE, HIDE_DIRS (;-separated).
function(require)
  foreach(v ${ARGN})
    if(NOT DEFINED ${v})
      message(FATAL_ERROR "run_consumer_test.cmake: ${v} is not set")
    endif()
  endforeach()
endfunction()

# run(<what> <expect: ok|fail> <command...>): runs it (under the hiding wrapper, if any); output in OUT.
function(run what expect)
  execute_process(COMMAND ${wrapper} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "[${what}]\n${out}${err}")
  if(expect STREQUAL "ok" AND NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (exit ${rc})")
  elseif(expect STREQUAL "fail" AND rc EQUAL 0)
    message(FATAL_ERROR "${what} succeeded, but it must fail")
  endif()
  set(OUT "${out}${err}" PARENT_SCOPE)
endfunction()

require(ACTION FFPLAN_PREFIX)
set(wrapper "")
if(ACTION STREQUAL "install")
  require(FFPLAN_BUILD_DIR)
  file(REMOVE_RECURSE "${FFPLAN_PREFIX}")
  run("install" ok ${CMAKE_COMMAND} --install "${FFPLAN_BUILD_DIR}" --prefix "${FFPLAN_PREFIX}")
  foreach(f include/ffplan/ffplan.hpp share/cmake/ffplan/ffplanConfig.cmake share/doc/ffplan/LICENSE)
    if(NOT EXISTS "${FFPLAN_PREFIX}/${f}")
      message(FATAL_ERROR "the install did not put ${f} under ${FFPLAN_PREFIX}")
    endif()
  endforeach()
  return()
endif()

require(CONSUMER_SOURCE_DIR CONSUMER_BINARY_DIR CONSUMER_GENERATOR CONSUMER_MODE)
set(cfg -S "${CONSUMER_SOURCE_DIR}" -G "${CONSUMER_GENERATOR}" "-DCONSUMER_MODE=${CONSUMER_MODE}"
        "-DCMAKE_PREFIX_PATH=${FFPLAN_PREFIX}" "-DFFPLAN_EXPECTED_PREFIX=${FFPLAN_PREFIX}"
        -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
if(CONSUMER_CXX_COMPILER)
  list(APPEND cfg "-DCMAKE_CXX_COMPILER=${CONSUMER_CXX_COMPILER}")
endif()
if(CONSUMER_BUILD_TYPE)
  list(APPEND cfg "-DCMAKE_BUILD_TYPE=${CONSUMER_BUILD_TYPE}")
endif()

if(HIDE_DIRS)
  find_program(UNSHARE unshare)
  execute_process(COMMAND id -u OUTPUT_VARIABLE uid OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(UNSHARE AND uid STREQUAL "0")
    set(mounts "")
    foreach(d ${HIDE_DIRS})
      get_filename_component(d "${d}" REALPATH)
      string(APPEND mounts "mount -t tmpfs -o size=1m,mode=0755 ffplan-hide '${d}' && ")
    endforeach()
    set(wrapper ${UNSHARE} -m -- sh -c "${mounts}exec \"$0\" \"$@\"")
    message(STATUS "SUNDIALS hidden in a private mount namespace: tmpfs over ${HIDE_DIRS}")
    # The hiding itself is checked: SUNDIALS' package config must be gone there.
    run("check the hiding" fail ${CMAKE_COMMAND} -E cat "${SUNDIALS_CONFIG_FILE}")
  else()
    list(APPEND cfg -DCMAKE_DISABLE_FIND_PACKAGE_SUNDIALS=ON)
    message(STATUS "not root or no unshare: SUNDIALS hidden with CMAKE_DISABLE_FIND_PACKAGE_SUNDIALS=ON")
  endif()
endif()

file(REMOVE_RECURSE "${CONSUMER_BINARY_DIR}")
run("configure consumer (${CONSUMER_MODE})" ok ${CMAKE_COMMAND} ${cfg} -B "${CONSUMER_BINARY_DIR}")
run("build consumer" ok ${CMAKE_COMMAND} --build "${CONSUMER_BINARY_DIR}" -j 2)
run("run consumer" ok "${CONSUMER_BINARY_DIR}/consumer")

if(CONSUMER_MODE STREQUAL "verify-missing")
  # REQUIRED COMPONENTS verify without SUNDIALS: configuring fails, with the package's one-line reason.
  list(TRANSFORM cfg REPLACE "^-DCONSUMER_MODE=.*" "-DCONSUMER_MODE=verify")
  run("configure consumer (verify, REQUIRED, no SUNDIALS)" fail ${CMAKE_COMMAND} ${cfg} -B "${CONSUMER_BINARY_DIR}-required")
  string(REGEX REPLACE "[ \n]+" " " flat "${OUT}")
  if(NOT flat MATCHES "Reason given by package: component verify: SUNDIALS")
    message(FATAL_ERROR "the failed configure does not give the package's reason (component verify: SUNDIALS ...)")
  endif()
endif()
