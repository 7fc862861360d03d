# Finds SUNDIALS (>= 6: CVODE + the serial N_Vector) through its CMake package, the one way used both by
# this build and by the installed ffplanConfig.cmake (component verify). Never downloads anything.
# Sets FFPLAN_SUNDIALS_FOUND, FFPLAN_SUNDIALS_TARGETS (imported targets to link) and, when not found,
# FFPLAN_SUNDIALS_REASON (one line). Debian 12: SUNDIALS 6.4 (SUNDIALS::cvode aliases cvode_shared);
# SUNDIALS 7 adds SUNDIALS::core, which is linked when present.
# FFPLAN_SUNDIALS_FIND_DEPENDENCY (set by the package config) looks SUNDIALS up with find_dependency, so
# that QUIET is forwarded and SUNDIALS is recorded as a transitive dependency of ffplan.
macro(ffplan_find_sundials)
  set(FFPLAN_SUNDIALS_FOUND FALSE)
  set(FFPLAN_SUNDIALS_TARGETS "")
  set(FFPLAN_SUNDIALS_REASON "")
  _ffplan_find_sundials_package()
  if(NOT SUNDIALS_FOUND)
    set(FFPLAN_SUNDIALS_REASON "SUNDIALS (CVODE) was not found: install it (Debian: apt-get install libsundials-dev) or point SUNDIALS_DIR at its lib/cmake/sundials")
  elseif(SUNDIALS_VERSION VERSION_LESS 6)
    set(FFPLAN_SUNDIALS_REASON "SUNDIALS ${SUNDIALS_VERSION} was found at ${SUNDIALS_DIR}; ffplan needs SUNDIALS 6 or newer")
  elseif(NOT TARGET SUNDIALS::cvode OR NOT TARGET SUNDIALS::nvecserial)
    set(FFPLAN_SUNDIALS_REASON "SUNDIALS ${SUNDIALS_VERSION} at ${SUNDIALS_DIR} has no SUNDIALS::cvode or SUNDIALS::nvecserial target")
  else()
    set(FFPLAN_SUNDIALS_FOUND TRUE)
    set(FFPLAN_SUNDIALS_TARGETS SUNDIALS::cvode SUNDIALS::nvecserial)
    if(TARGET SUNDIALS::core)
      list(APPEND FFPLAN_SUNDIALS_TARGETS SUNDIALS::core)
    endif()
  endif()
endmacro()

# A function, so that find_dependency's return() on failure leaves only this function; REQUIRED is never
# forwarded (the caller reports the reason in one line instead of failing inside SUNDIALS' lookup).
function(_ffplan_find_sundials_package)
  set(SUNDIALS_FOUND FALSE PARENT_SCOPE)
  if(FFPLAN_SUNDIALS_FIND_DEPENDENCY)
    include(CMakeFindDependencyMacro)
    set(${CMAKE_FIND_PACKAGE_NAME}_FIND_REQUIRED FALSE)
    find_dependency(SUNDIALS CONFIG COMPONENTS cvode nvecserial)
  else()
    find_package(SUNDIALS CONFIG QUIET COMPONENTS cvode nvecserial)
  endif()
  set(SUNDIALS_FOUND "${SUNDIALS_FOUND}" PARENT_SCOPE)
  set(SUNDIALS_VERSION "${SUNDIALS_VERSION}" PARENT_SCOPE)
  set(SUNDIALS_DIR "${SUNDIALS_DIR}" PARENT_SCOPE)
endfunction()
