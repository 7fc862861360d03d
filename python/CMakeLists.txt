# ffplan._core: the pybind11 extension module (built by scikit-build-core from pyproject.toml, or by
# hand with -DFFPLAN_BUILD_PYTHON=ON). pybind11 comes from its CMake config: pip's pybind11 provides it
# (scikit-build-core puts it on the prefix path; by hand, `python -m pybind11 --cmakedir` is asked).
# Nothing is downloaded.
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT pybind11_DIR)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m pybind11 --cmakedir
                  OUTPUT_VARIABLE _ffplan_pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_ffplan_pybind11_dir)
    set(pybind11_DIR "${_ffplan_pybind11_dir}" CACHE PATH "pybind11 CMake config directory")
  endif()
endif()
find_package(pybind11 CONFIG REQUIRED)

if(NOT TARGET ffplan::verify)
  message(FATAL_ERROR "the Python module needs ffplan::verify (SUNDIALS CVODE): configure with FFPLAN_BUILD_VERIFY=ON")
endif()

pybind11_add_module(_core MODULE src/module.cpp src/bind_params.cpp src/bind_dynamics.cpp src/bind_transform.cpp
  src/bind_planner.cpp src/bind_verify.cpp src/bind_reachability.cpp src/bind_simulate.cpp
  src/bind_limits.cpp src/bind_maneuver.cpp)
target_link_libraries(_core PRIVATE ffplan::verify)
target_compile_options(_core PRIVATE -Wall -Wextra)

# Into the wheel's ffplan/ package (pyproject.toml installs only this component).
install(TARGETS _core LIBRARY DESTINATION ffplan COMPONENT python)
