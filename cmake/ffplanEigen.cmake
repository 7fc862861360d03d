# Finds Eigen 3.3+ (target Eigen3::Eigen). First the usual places (the system's package, Eigen3_DIR,
# CMAKE_PREFIX_PATH); where there is none, the cmeel-eigen wheel that pyproject.toml lists in its build
# requirements, which installs Eigen's CMake package under <site-packages>/cmeel.prefix. So a wheel
# builds with the system's Eigen when it is there and with the PyPI one otherwise. Never downloads.
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  set(_ffplan_cmeel_hints "")
  # scikit-build-core puts the build environment's site-packages on CMAKE_PREFIX_PATH.
  foreach(_p IN LISTS CMAKE_PREFIX_PATH)
    list(APPEND _ffplan_cmeel_hints "${_p}/cmeel.prefix")
  endforeach()
  if(Python_EXECUTABLE)
    execute_process(COMMAND "${Python_EXECUTABLE}" -c "import os, cmeel.consts as c; print(os.path.join(os.path.dirname(os.path.dirname(c.__file__)), c.CMEEL_PREFIX))"
                    OUTPUT_VARIABLE _ffplan_cmeel_out OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    list(APPEND _ffplan_cmeel_hints ${_ffplan_cmeel_out})
  endif()
  find_package(Eigen3 3.3 NO_MODULE HINTS ${_ffplan_cmeel_hints})
  if(NOT Eigen3_FOUND)
    message(FATAL_ERROR "ffplan needs Eigen 3.3 or newer: install it (Debian: apt-get install libeigen3-dev; "
                        "PyPI: pip install cmeel-eigen) or set Eigen3_DIR")
  endif()
endif()
message(STATUS "ffplan: Eigen ${Eigen3_VERSION} (${Eigen3_DIR})")
