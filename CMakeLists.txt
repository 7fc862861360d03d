cmake_minimum_required(VERSION 3.18)
project(ffplan VERSION 0.1.0 DESCRIPTION "Planning maneuvers of planar free-floating space robots" LANGUAGES CXX)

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

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# ffplan::ffplan: the header-only core (Eigen only; no heap, no exceptions).
add_library(ffplan INTERFACE)
add_library(ffplan::ffplan ALIAS ffplan)
target_include_directories(ffplan INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(ffplan INTERFACE cxx_std_17)
target_link_libraries(ffplan INTERFACE Eigen3::Eigen)
set(ffplan_export_targets ffplan)

# ffplan::verify: the CVODE attitude verifier and simulator (links SUNDIALS).
if(FFPLAN_BUILD_VERIFY)
  include(ffplanSundials)
  add_library(ffplan_verify INTERFACE)
  add_library(ffplan::verify ALIAS ffplan_verify)
  set_target_properties(ffplan_verify PROPERTIES EXPORT_NAME verify)
  target_link_libraries(ffplan_verify INTERFACE ffplan ${FFPLAN_SUNDIALS_TARGETS})
  list(APPEND ffplan_export_targets ffplan_verify)
endif()

function(ffplan_sanitize target)
  if(FFPLAN_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# Install and export.
install(DIRECTORY include/ffplan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ${ffplan_export_targets} EXPORT ffplanTargets)
set(FFPLAN_CMAKEDIR ${CMAKE_INSTALL_DATADIR}/cmake/ffplan)
install(EXPORT ffplanTargets NAMESPACE ffplan:: DESTINATION ${FFPLAN_CMAKEDIR})
configure_package_config_file(cmake/ffplanConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ffplanConfig.cmake
  INSTALL_DESTINATION ${FFPLAN_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ffplanConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ffplanConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ffplanConfigVersion.cmake
  cmake/ffplanSundials.cmake DESTINATION ${FFPLAN_CMAKEDIR})

if(FFPLAN_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(FFPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FFPLAN_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(FFPLAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
