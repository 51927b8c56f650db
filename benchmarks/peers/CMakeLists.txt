# Peer solvers on identical QP sequences. Built only when PATHMPC_DAQP_DIR names a DAQP
# build: a source tree built with its own CMake (include/api.h, build/libdaqpstat.a) or an
# install prefix (include/daqp/api.h, lib/libdaqpstat.a). DAQP is never vendored nor required;
# docs/benchmarks.md ("Against DAQP") says how to fetch and build it.
find_path(PATHMPC_DAQP_INCLUDE_DIR api.h
  PATHS ${PATHMPC_DAQP_DIR}/include ${PATHMPC_DAQP_DIR}/include/daqp NO_DEFAULT_PATH)
find_library(PATHMPC_DAQP_LIBRARY NAMES daqpstat
  PATHS ${PATHMPC_DAQP_DIR}/build ${PATHMPC_DAQP_DIR}/lib NO_DEFAULT_PATH)
if(NOT PATHMPC_DAQP_INCLUDE_DIR OR NOT PATHMPC_DAQP_LIBRARY)
  message(FATAL_ERROR "PATHMPC_DAQP_DIR=${PATHMPC_DAQP_DIR}: no DAQP build there (api.h under "
                      "include/ or include/daqp/, libdaqpstat.a under build/ or lib/)")
endif()
message(STATUS "pathmpc: comparing with DAQP from ${PATHMPC_DAQP_DIR}")

add_executable(compare_daqp compare_daqp.cpp)
target_include_directories(compare_daqp SYSTEM PRIVATE ${PATHMPC_DAQP_INCLUDE_DIR})
target_link_libraries(compare_daqp PRIVATE pathmpc::pathmpc pathmpc_instances pathmpc_warnings
                                           ${PATHMPC_DAQP_LIBRARY} m)
target_compile_options(compare_daqp PRIVATE ${_pathmpc_bench_options})

# compare_daqp_all: dump the documented sequences with bench_closed_loop and compare each
# (docs/benchmarks.md, "Against DAQP").
add_custom_target(compare_daqp_all
  COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:bench_closed_loop>
          -DCOMPARE=$<TARGET_FILE:compare_daqp> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/sequences
          -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_all.cmake
  DEPENDS bench_closed_loop compare_daqp USES_TERMINAL
  COMMENT "pathmpc against DAQP on identical QP sequences")
