cmake_minimum_required(VERSION 3.18)

# The version is written once, in include/ffplan/version.hpp (what C++ users see); this build and
# pyproject.toml (scikit-build-core's regex provider) read it from there.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/ffplan/version.hpp" _ffplan_version_lines
     REGEX "^#define FFPLAN_VERSION_(MAJOR|MINOR|PATCH|STRING) ")
foreach(_part MAJOR MINOR PATCH STRING)
  string(REGEX MATCH "FFPLAN_VERSION_${_part} \"?([0-9.]+)\"?" _m "${_ffplan_version_lines}")
  set(_ffplan_version_${_part} "${CMAKE_MATCH_1}")
endforeach()
if(NOT "${_ffplan_version_MAJOR}.${_ffplan_version_MINOR}.${_ffplan_version_PATCH}" STREQUAL "${_ffplan_version_STRING}")
  message(FATAL_ERROR "include/ffplan/version.hpp: FFPLAN_VERSION_STRING \"${_ffplan_version_STRING}\" does not match "
                      "MAJOR.MINOR.PATCH ${_ffplan_version_MAJOR}.${_ffplan_version_MINOR}.${_ffplan_version_PATCH}")
endif()
project(ffplan VERSION ${_ffplan_version_STRING} DESCRIPTION "Planning maneuvers of planar free-floating space robots"
        LANGUAGES CXX)

# PROJECT_IS_TOP_LEVEL exists from CMake 3.21 on; the minimum stays 3.18 (Debian 11, Ubuntu 20.04 with
# Kitware's 3.18+ packages), so compute it for older CMake.
if(CMAKE_VERSION VERSION_LESS 3.21)
  if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
    set(PROJECT_IS_TOP_LEVEL ON)
  else()
    set(PROJECT_IS_TOP_LEVEL OFF)
  endif()
endif()

option(FFPLAN_BUILD_TESTS "Build the ctest verification suite" ${PROJECT_IS_TOP_LEVEL})
option(FFPLAN_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(FFPLAN_BUILD_VERIFY "Provide ffplan::verify (needs SUNDIALS CVODE)" ON)
option(FFPLAN_BUILD_PYTHON "Build the pybind11 extension module" OFF)
option(FFPLAN_BUILD_BENCH "Build the benchmarks" OFF)
option(FFPLAN_SANITIZE "Build tests and examples with AddressSanitizer and UBSan" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(ffplanEigen)

# ffplan::ffplan: the header-only core (Eigen only; no heap, no exceptions).
add_library(ffplan INTERFACE)
add_library(ffplan::ffplan ALIAS ffplan)
target_include_directories(ffplan INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(ffplan INTERFACE cxx_std_17)
target_link_libraries(ffplan INTERFACE Eigen3::Eigen)

# ffplan::verify: the CVODE attitude verifier and simulator (links SUNDIALS).
if(FFPLAN_BUILD_VERIFY)
  include(ffplanSundials)
  ffplan_find_sundials()
  if(NOT FFPLAN_SUNDIALS_FOUND)
    message(FATAL_ERROR "ffplan::verify: ${FFPLAN_SUNDIALS_REASON}; or configure with -DFFPLAN_BUILD_VERIFY=OFF")
  endif()
  message(STATUS "ffplan::verify: SUNDIALS ${SUNDIALS_VERSION} (${SUNDIALS_DIR})")
  add_library(ffplan_verify INTERFACE)
  add_library(ffplan::verify ALIAS ffplan_verify)
  set_target_properties(ffplan_verify PROPERTIES EXPORT_NAME verify)
  target_link_libraries(ffplan_verify INTERFACE ffplan ${FFPLAN_SUNDIALS_TARGETS})
endif()

function(ffplan_sanitize target)
  if(FFPLAN_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# Install and export. Two export sets: ffplanTargets (ffplan::ffplan, Eigen only) is always loaded;
# ffplanVerifyTargets (ffplan::verify) only for find_package(ffplan COMPONENTS verify), after SUNDIALS.
install(DIRECTORY include/ffplan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(FFPLAN_CMAKEDIR ${CMAKE_INSTALL_DATADIR}/cmake/ffplan)
install(TARGETS ffplan EXPORT ffplanTargets)
install(EXPORT ffplanTargets NAMESPACE ffplan:: DESTINATION ${FFPLAN_CMAKEDIR})
if(FFPLAN_BUILD_VERIFY)
  install(TARGETS ffplan_verify EXPORT ffplanVerifyTargets)
  install(EXPORT ffplanVerifyTargets NAMESPACE ffplan:: DESTINATION ${FFPLAN_CMAKEDIR})
  set(FFPLAN_PACKAGE_HAS_VERIFY TRUE)
else()
  set(FFPLAN_PACKAGE_HAS_VERIFY FALSE)
endif()
configure_package_config_file(cmake/ffplanConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ffplanConfig.cmake
  INSTALL_DESTINATION ${FFPLAN_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ffplanConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ffplanConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ffplanConfigVersion.cmake
  cmake/ffplanSundials.cmake DESTINATION ${FFPLAN_CMAKEDIR})
# The licence and the citation go with the package (share/doc/ffplan).
install(FILES LICENSE CITATION.cff CHANGELOG.md README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(FFPLAN_BUILD_EXAMPLES AND FFPLAN_BUILD_VERIFY)
  add_subdirectory(examples)
elseif(FFPLAN_BUILD_EXAMPLES)
  message(STATUS "ffplan: examples skipped (they use ffplan::verify; FFPLAN_BUILD_VERIFY is OFF)")
endif()
if(FFPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FFPLAN_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(FFPLAN_BUILD_BENCH)
  if(NOT FFPLAN_BUILD_VERIFY)
    message(FATAL_ERROR "FFPLAN_BUILD_BENCH needs FFPLAN_BUILD_VERIFY=ON (the benchmarks time ffplan::verify too)")
  endif()
  add_subdirectory(bench)
endif()
