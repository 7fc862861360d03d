# Finds SUNDIALS CVODE + serial N_Vector and sets FFPLAN_SUNDIALS_TARGETS.
# Works with SUNDIALS 6.x (Debian 12: SUNDIALS::cvode is an alias of cvode_shared) and 7.x.
# Used by the build and by the installed ffplanConfig.cmake. Never downloads anything.
if(NOT DEFINED FFPLAN_SUNDIALS_TARGETS)
  find_package(SUNDIALS 6 CONFIG QUIET COMPONENTS cvode nvecserial)
  if(SUNDIALS_FOUND AND TARGET SUNDIALS::cvode AND TARGET SUNDIALS::nvecserial)
    set(FFPLAN_SUNDIALS_TARGETS SUNDIALS::cvode SUNDIALS::nvecserial)
    if(TARGET SUNDIALS::core)
      list(APPEND FFPLAN_SUNDIALS_TARGETS SUNDIALS::core)
    endif()
  else()
    # Fallback without a CMake package: plain libraries and headers.
    find_path(FFPLAN_SUNDIALS_INCLUDE_DIR cvode/cvode.h)
    find_library(FFPLAN_SUNDIALS_CVODE_LIB sundials_cvode)
    find_library(FFPLAN_SUNDIALS_NVEC_LIB sundials_nvecserial)
    find_library(FFPLAN_SUNDIALS_CORE_LIB sundials_core)
    if(NOT FFPLAN_SUNDIALS_INCLUDE_DIR OR NOT FFPLAN_SUNDIALS_CVODE_LIB OR NOT FFPLAN_SUNDIALS_NVEC_LIB)
      message(FATAL_ERROR "ffplan::verify needs SUNDIALS CVODE (Debian: apt-get install libsundials-dev), "
                          "or configure with -DFFPLAN_BUILD_VERIFY=OFF")
    endif()
    if(NOT TARGET ffplan_sundials)
      add_library(ffplan_sundials INTERFACE IMPORTED)
      set(_libs ${FFPLAN_SUNDIALS_CVODE_LIB} ${FFPLAN_SUNDIALS_NVEC_LIB})
      if(FFPLAN_SUNDIALS_CORE_LIB)
        list(APPEND _libs ${FFPLAN_SUNDIALS_CORE_LIB})
      endif()
      set_target_properties(ffplan_sundials PROPERTIES
        INTERFACE_INCLUDE_DIRECTORIES "${FFPLAN_SUNDIALS_INCLUDE_DIR}"
        INTERFACE_LINK_LIBRARIES "${_libs}")
    endif()
    set(FFPLAN_SUNDIALS_TARGETS ffplan_sundials)
  endif()
endif()
