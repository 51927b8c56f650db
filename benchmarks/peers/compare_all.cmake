# Dumps the QP sequences of docs/benchmarks.md's table against DAQP (the thesis obstacle scenario, 320 QPs each) and
# replays each through pathmpc and DAQP side by side (compare_daqp). Pin it to one core for
# stable figures: taskset -c 1 cmake --build build-bench --target compare_daqp_all.
#   cmake -DBENCH=<bench_closed_loop> -DCOMPARE=<compare_daqp> -DWORK=<dir> -P compare_all.cmake
foreach(_case "20;fixed" "35;fixed" "50;fixed" "100;fixed" "20;moving" "100;moving")
  list(GET _case 0 _np)
  list(GET _case 1 _lin)
  set(_dir ${WORK}/np${_np}_${_lin})
  file(REMOVE_RECURSE ${_dir})
  execute_process(COMMAND ${BENCH} --dump-qps ${_dir} --np ${_np} --linearisation ${_lin}
    OUTPUT_QUIET RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "bench_closed_loop --dump-qps ${_dir} failed (${_rc})")
  endif()
  execute_process(COMMAND ${COMPARE} --sequence ${_dir} --label "Np ${_np} ${_lin}"
    RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "compare_daqp on ${_dir} failed (${_rc})")
  endif()
endforeach()
