# Runs pathmpc-sim once and compares the SHA-256 of its log without the timing columns
# (solve_time_us, step_time_us) with an expected digest: a bit-for-bit regression check of a
# closed-loop run. Used by the pathmpc_sim:regression_* ctests in tools/CMakeLists.txt.
#   cmake -DSIM=<exe> -DARGS="a|b|c" -DOUT=<dir> [-DEXPECT_SHA256=<hex>] -P check_log_digest.cmake
# Without EXPECT_SHA256 the digest is printed (how the expected values were made, with the
# build whose results they pin).
string(REPLACE "|" ";" _args "${ARGS}")
file(REMOVE_RECURSE "${OUT}")
execute_process(COMMAND "${SIM}" ${_args} --out "${OUT}" --quiet --no-plot
  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT EXISTS "${OUT}/log.csv")
  message(FATAL_ERROR "pathmpc-sim ${_args} wrote no log (exit ${rc}): ${err}")
endif()
file(STRINGS "${OUT}/log.csv" _lines)
list(GET _lines 0 _header)
string(REPLACE "," ";" _names "${_header}")
list(FIND _names solve_time_us _solve)
list(FIND _names step_time_us _step)
if(_solve LESS 0 OR _step LESS 0)
  message(FATAL_ERROR "log.csv has no solve_time_us or step_time_us column: ${_header}")
endif()
set(_kept "")
foreach(_line IN LISTS _lines)
  string(REPLACE "," ";" _fields "${_line}")
  list(REMOVE_AT _fields ${_step} ${_solve})
  string(REPLACE ";" "," _row "${_fields}")
  string(APPEND _kept "${_row}\n")
endforeach()
string(SHA256 _digest "${_kept}")
if(NOT DEFINED EXPECT_SHA256)
  message(STATUS "exit ${rc}, digest ${_digest}")
elseif(NOT _digest STREQUAL "${EXPECT_SHA256}")
  message(FATAL_ERROR "pathmpc-sim ${_args}: the log's digest is ${_digest}, expected "
                      "${EXPECT_SHA256}: the run no longer reproduces the pinned results bit for bit")
else()
  message(STATUS "digest ${_digest} as expected (exit ${rc})")
endif()
