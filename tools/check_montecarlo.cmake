# Checks of pathmpc-montecarlo for ctest (tools/CMakeLists.txt, the pathmpc-montecarlo block).
#   cmake -DMC=<exe> -DMODE=<mode> -DWORK=<dir> [-DARGS="a|b"] [-DEXPECT_RC=n]
#         [-DEXPECT_STDERR=regex] [-DEXPECT_SUMMARY=regex] [-DEXPECT_CSV=regex]
#         [-DSIM=<pathmpc-sim>] -P check_montecarlo.cmake
# MODE run:           runs MC with ARGS (and --out WORK), checks the exit code and stderr, and
#                     where given that a line of WORK/summary.json and one of WORK/scenes.csv
#                     match EXPECT_SUMMARY and EXPECT_CSV.
# MODE deterministic: runs the same sample with --jobs 1 and --jobs 2 (and --no-timing) and
#                     requires byte-identical scenes.csv and summary.json (but its command_line).
# MODE replay:        writes the scenes of ARGS' seed with --write-scenario and runs each with
#                     pathmpc-sim, which must accept it (exit 0 or 1, not 2).
string(REPLACE "|" ";" _args "${ARGS}")
file(REMOVE_RECURSE "${WORK}")

function(run_mc out_dir)
  execute_process(COMMAND "${MC}" ${ARGN} --out "${out_dir}"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "pathmpc-montecarlo ${ARGN}\n-- exit ${rc}\n-- stdout: ${out}\n-- stderr: ${err}")
  set(rc "${rc}" PARENT_SCOPE)
  set(err "${err}" PARENT_SCOPE)
  set(out "${out}" PARENT_SCOPE)
endfunction()

if(MODE STREQUAL "run")
  run_mc("${WORK}" ${_args})
  if(NOT rc STREQUAL "${EXPECT_RC}")
    message(FATAL_ERROR "exit code ${rc}, expected ${EXPECT_RC}")
  endif()
  if(DEFINED EXPECT_STDERR AND NOT err MATCHES "${EXPECT_STDERR}")
    message(FATAL_ERROR "stderr does not match '${EXPECT_STDERR}'")
  endif()
  # Each regex must match one line of its file (file(STRINGS): lines without their newline).
  foreach(_check "summary.json|${EXPECT_SUMMARY}" "scenes.csv|${EXPECT_CSV}")
    string(FIND "${_check}" "|" _bar)
    string(SUBSTRING "${_check}" 0 ${_bar} _file)
    math(EXPR _bar "${_bar} + 1")
    string(SUBSTRING "${_check}" ${_bar} -1 _expect)
    if(_expect)
      file(STRINGS "${WORK}/${_file}" _lines REGEX "${_expect}")
      if(NOT _lines)
        message(FATAL_ERROR "no line of ${_file} matches '${_expect}'")
      endif()
    endif()
  endforeach()
elseif(MODE STREQUAL "deterministic")
  foreach(_jobs 1 2)
    run_mc("${WORK}/jobs${_jobs}" ${_args} --no-timing --quiet --jobs ${_jobs})
    if(NOT rc STREQUAL "0")
      message(FATAL_ERROR "--jobs ${_jobs}: exit code ${rc}, expected 0")
    endif()
  endforeach()
  execute_process(COMMAND "${CMAKE_COMMAND}" -E compare_files
    "${WORK}/jobs1/scenes.csv" "${WORK}/jobs2/scenes.csv" RESULT_VARIABLE _differ)
  if(_differ)
    message(FATAL_ERROR "scenes.csv differs between --jobs 1 and --jobs 2")
  endif()
  # The summaries differ in their command_line only.
  foreach(_jobs 1 2)
    file(READ "${WORK}/jobs${_jobs}/summary.json" _summary${_jobs})
    string(REGEX REPLACE "\"command_line\": [^\n]*\n" "" _summary${_jobs} "${_summary${_jobs}}")
  endforeach()
  if(NOT _summary1 STREQUAL _summary2)
    message(FATAL_ERROR "summary.json differs between --jobs 1 and --jobs 2 (beyond command_line)")
  endif()
elseif(MODE STREQUAL "replay")
  run_mc("${WORK}" ${_args})
  if(NOT rc STREQUAL "0")
    message(FATAL_ERROR "--write-scenario: exit code ${rc}, expected 0")
  endif()
  string(STRIP "${out}" _files)
  string(REPLACE "\n" ";" _files "${_files}")
  if(NOT _files)
    message(FATAL_ERROR "--write-scenario printed no file")
  endif()
  foreach(_file ${_files})
    execute_process(COMMAND "${SIM}" "${_file}" --out "${WORK}/sim" --quiet --no-plot
      RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_VARIABLE _err)
    if(NOT (_rc STREQUAL "0" OR _rc STREQUAL "1"))
      message(FATAL_ERROR "pathmpc-sim ${_file}: exit code ${_rc}: ${_err}")
    endif()
  endforeach()
else()
  message(FATAL_ERROR "unknown MODE '${MODE}'")
endif()
