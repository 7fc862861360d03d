# A tiny outside project that uses an installed ffplan through its CMake package.
cmake_minimum_required(VERSION 3.18)
project(ffplan_consumer LANGUAGES CXX)

find_package(ffplan 0.1 CONFIG REQUIRED)

# The package must come from the scratch install prefix, not from the source or build tree.
if(DEFINED FFPLAN_EXPECTED_PREFIX)
  file(REAL_PATH "${ffplan_DIR}" _found)
  file(REAL_PATH "${FFPLAN_EXPECTED_PREFIX}" _prefix)
  string(FIND "${_found}" "${_prefix}/" _pos)
  if(NOT _pos EQUAL 0)
    message(FATAL_ERROR "ffplan found at ${_found}, expected under ${_prefix}")
  endif()
  message(STATUS "ffplan ${ffplan_VERSION} found at ${_found}")
endif()

foreach(t ffplan::ffplan ffplan::verify)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "the installed ffplan package does not define ${t}")
  endif()
endforeach()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ffplan::ffplan ffplan::verify)
target_compile_options(consumer PRIVATE -Wall -Wextra)
