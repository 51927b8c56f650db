# bench_closed_loop (its --budget run is a ctest) and qp_solve (a tool with ctests) build with the
# tests or the benchmarks; the Google Benchmark suites bench_micro and bench_qp only with
# PATHMPC_BUILD_BENCHMARKS (the bench preset): the test build never runs them.
if(PATHMPC_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# ---- benchmark suite: closed loop, micro-benchmarks, 50 ms budget check ---------------------------
string(TOUPPER "${CMAKE_BUILD_TYPE}" _pathmpc_bench_config)
set(_pathmpc_bench_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_pathmpc_bench_config}}")
if(PATHMPC_NATIVE)
  string(APPEND _pathmpc_bench_flags " -march=native")
endif()
string(STRIP "${_pathmpc_bench_flags}" _pathmpc_bench_flags)
# GCC 12's own AVX-512 headers (_mm512_undefined_ps: `__m512 __Y = __Y;`) trip -Werror=(maybe-)
# uninitialized once Eigen's AVX-512 packets are inlined at -O3 -march=native (GCC PR 105593,
# fixed in later releases). Only the benchmark targets, only that configuration.
set(_pathmpc_bench_options)
if(PATHMPC_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"
   AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND _pathmpc_bench_options -Wno-uninitialized -Wno-maybe-uninitialized)
endif()

add_executable(bench_closed_loop bench_closed_loop.cpp)
target_link_libraries(bench_closed_loop PRIVATE pathmpc::pathmpc pathmpc_instances pathmpc_warnings)
target_compile_options(bench_closed_loop PRIVATE ${_pathmpc_bench_options})
target_compile_definitions(bench_closed_loop PRIVATE
  PATHMPC_BENCH_FLAGS="${_pathmpc_bench_flags}"
  PATHMPC_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  PATHMPC_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The Google Benchmark suites: micro-benchmarks of the pipeline's stages, and the QP solver.
if(PATHMPC_BUILD_BENCHMARKS)
  foreach(_suite bench_micro bench_qp)
    add_executable(${_suite} ${_suite}.cpp)
    target_link_libraries(${_suite} PRIVATE pathmpc::pathmpc pathmpc_instances pathmpc_warnings
                                            benchmark::benchmark)
    target_compile_options(${_suite} PRIVATE ${_pathmpc_bench_options})
  endforeach()
endif()

# The only benchmark ctest runs: the closed loop at Np = 20, 25, 35 (fixed/moving, double/float),
# every step under 50 ms and usable. Three orders of magnitude of margin; no tighter wall clock.
if(PATHMPC_BUILD_TESTS)
  add_test(NAME budget_closed_loop COMMAND bench_closed_loop --budget)
  set_tests_properties(budget_closed_loop PROPERTIES LABELS budget TIMEOUT 300)
  # With longitudinal control (the acceleration as a second input) at Np = 40.
  add_test(NAME budget_closed_loop_longitudinal
    COMMAND bench_closed_loop --budget --np 40 --longitudinal on)
  set_tests_properties(budget_closed_loop_longitudinal PROPERTIES LABELS budget TIMEOUT 300)
endif()
# ---- end of the benchmark suite -----------------------------------------------------------------

# ---- QP solver: qp_solve tool and its tests (bench_qp: above) -----------------------------------
add_executable(qp_solve qp_solve.cpp)
target_link_libraries(qp_solve PRIVATE pathmpc::pathmpc pathmpc_instances pathmpc_warnings)
target_compile_options(qp_solve PRIVATE ${_pathmpc_bench_options})

if(PATHMPC_BUILD_TESTS)
  # Runs TOOL with ARGS; checks the exit code, the last line of stdout and stderr (regexes).
  set(_qp_check ${CMAKE_CURRENT_BINARY_DIR}/qp_solve_check.cmake)
  file(WRITE ${_qp_check} [=[
execute_process(COMMAND ${TOOL} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL EXPECT_RC)
  message(FATAL_ERROR "exit code ${rc}, expected ${EXPECT_RC}\nstdout:\n${out}\nstderr:\n${err}")
endif()
string(STRIP "${out}" out)
string(REGEX REPLACE "^.*\n" "" last "${out}")
if(DEFINED LAST_LINE AND NOT last MATCHES "${LAST_LINE}")
  message(FATAL_ERROR "last line of stdout\n${last}\ndoes not match ${LAST_LINE}")
endif()
if(DEFINED STDERR AND NOT err MATCHES "${STDERR}")
  message(FATAL_ERROR "stderr\n${err}\ndoes not match ${STDERR}")
endif()
message(STATUS "${last}")
]=])
  set(_qp_mm ${PROJECT_SOURCE_DIR}/tests/data/maros_meszaros)
  add_test(NAME qp_solve_maros_meszaros
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:qp_solve> -DARGS=${_qp_mm}/HS118.SIF -DEXPECT_RC=0
      [=[-DLAST_LINE=^\{"name":"HS118","status":"optimal","objective":664\.82045.*\}$]=]
      -P ${_qp_check})
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/qp_solve_malformed.qps
    "NAME BAD\nROWS\n N obj\n L r1\nCOLUMNS\n x r1 one\nENDATA\n")
  add_test(NAME qp_solve_malformed
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:qp_solve>
      -DARGS=${CMAKE_CURRENT_BINARY_DIR}/qp_solve_malformed.qps -DEXPECT_RC=2
      "-DSTDERR=line 6: not a number: 'one'" -P ${_qp_check})
  # A QP larger than the dense-size limit is refused before it is allocated (exit 2).
  add_test(NAME qp_solve_too_large
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:qp_solve>
      "-DARGS=${_qp_mm}/HS118.SIF;--max-dense-gb;1e-6" -DEXPECT_RC=2
      "-DSTDERR=the dense QP of 15 variables and 17 rows needs 4.47e-06 GB, more than the limit of 1e-06 GB"
      -P ${_qp_check})
  # A sequence: two identical QPs (H kept), then one of another size (new reserve).
  set(_qp_seq ${CMAKE_CURRENT_BINARY_DIR}/qp_sequence)
  file(MAKE_DIRECTORY ${_qp_seq})
  file(COPY_FILE ${_qp_mm}/HS21.SIF ${_qp_seq}/step_000.qps ONLY_IF_DIFFERENT)
  file(COPY_FILE ${_qp_mm}/HS21.SIF ${_qp_seq}/step_001.qps ONLY_IF_DIFFERENT)
  file(COPY_FILE ${_qp_mm}/HS35.SIF ${_qp_seq}/step_002.qps ONLY_IF_DIFFERENT)
  add_test(NAME qp_solve_sequence
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:qp_solve> "-DARGS=--sequence;${_qp_seq};--repeat;3"
      -DEXPECT_RC=0
      [=[-DLAST_LINE="count":3,"repeat":3,"not_optimal":0,.*"qps":\[\{"name":"step_000","status":"optimal".*"name":"step_002","status":"optimal"]=]
      -P ${_qp_check})
  set_tests_properties(qp_solve_maros_meszaros qp_solve_malformed qp_solve_too_large qp_solve_sequence
    PROPERTIES LABELS tool)
endif()
# ---- end of the QP solver section ----------------------------------------------------------------

# pathmpc against DAQP on identical QP sequences: only with -DPATHMPC_DAQP_DIR=<a DAQP build>.
set(PATHMPC_DAQP_DIR "" CACHE PATH "a DAQP build or install to compare the QP solver with (optional)")
if(PATHMPC_DAQP_DIR)
  add_subdirectory(peers)
endif()
