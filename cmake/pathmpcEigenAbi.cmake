# pathmpc_eigen_abi(<out-var> [OPTIONS <compile option>...])
#
# The Eigen settings that decide how Eigen lays out and allocates matrices, under this build's
# C++ flags (CMAKE_CXX_FLAGS and those of CMAKE_BUILD_TYPE) plus OPTIONS: a list of compile
# definitions,
#   PATHMPC_INSTANCES_EIGEN_MAX_ALIGN_BYTES=<n>;PATHMPC_INSTANCES_EIGEN_MAX_STATIC_ALIGN_BYTES=<n>;
#   PATHMPC_INSTANCES_EIGEN_DEFAULT_ALIGN_BYTES=<n>;PATHMPC_INSTANCES_EIGEN_MALLOC_ALREADY_ALIGNED=<0|1>
# pathmpc::instances carries them, and pathmpc/detail/instances_abi.hpp refuses a file that sees
# other values. The probe (pathmpc_eigen_abi.cpp) is compiled, not run, so this works when
# cross-compiling too; its result is cached per compiler, flags and Eigen.
function(pathmpc_eigen_abi out)
  cmake_parse_arguments(ARG "" "" "OPTIONS" ${ARGN})
  set(_flags "${CMAKE_CXX_FLAGS}")
  if(CMAKE_BUILD_TYPE)
    string(TOUPPER "${CMAKE_BUILD_TYPE}" _config)
    string(APPEND _flags " ${CMAKE_CXX_FLAGS_${_config}}")
  endif()
  file(SHA1 ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/pathmpc_eigen_abi.cpp _probe)
  string(SHA1 _key "${_probe};${CMAKE_CXX_COMPILER};${_flags};${ARG_OPTIONS};${Eigen3_DIR};${EIGEN3_VERSION_STRING}")
  if(DEFINED CACHE{_PATHMPC_EIGEN_ABI_${_key}})
    set(${out} "${_PATHMPC_EIGEN_ABI_${_key}}" PARENT_SCOPE)
    return()
  endif()
  set(_dir ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/pathmpc_eigen_abi)
  set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
  if(CMAKE_BUILD_TYPE)
    set(CMAKE_TRY_COMPILE_CONFIGURATION ${CMAKE_BUILD_TYPE})
  endif()
  try_compile(_ok ${_dir} ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/pathmpc_eigen_abi.cpp
    COMPILE_DEFINITIONS ${ARG_OPTIONS}
    LINK_LIBRARIES Eigen3::Eigen
    CXX_STANDARD 17
    OUTPUT_VARIABLE _log
    COPY_FILE ${_dir}/probe.a)
  if(_ok)
    file(STRINGS ${_dir}/probe.a _abi REGEX "PATHMPC_EIGEN_ABI\\[[0-9,]*\\]")
  endif()
  if(NOT _ok OR NOT _abi MATCHES "PATHMPC_EIGEN_ABI\\[([0-9]+),([0-9]+),([0-9]+),([0-9]+)\\]")
    message(FATAL_ERROR "pathmpc: could not read Eigen's alignment settings for pathmpc::instances "
                        "(cmake/pathmpc_eigen_abi.cpp):\n${_log}")
  endif()
  set(_names MAX_ALIGN_BYTES MAX_STATIC_ALIGN_BYTES DEFAULT_ALIGN_BYTES MALLOC_ALREADY_ALIGNED)
  set(_defs)
  set(_values "${CMAKE_MATCH_1};${CMAKE_MATCH_2};${CMAKE_MATCH_3};${CMAKE_MATCH_4}")
  foreach(_name _value IN ZIP_LISTS _names _values)
    string(REGEX REPLACE "^0+([0-9])" "\\1" _value "${_value}")  # the probe writes 3 digits
    list(APPEND _defs PATHMPC_INSTANCES_EIGEN_${_name}=${_value})
  endforeach()
  set(_PATHMPC_EIGEN_ABI_${_key} "${_defs}" CACHE INTERNAL "")
  set(${out} "${_defs}" PARENT_SCOPE)
endfunction()
