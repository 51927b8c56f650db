# The scenario runner `pathmpc-sim` and the code it shares with the examples and tests.
# nlohmann_json and fmt are used only here, by the examples and by the tests; never by the core.
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)

# Scenario files (JSON) -> pathmpc::tools::Scenario.
add_library(pathmpc_scenario STATIC scenario.cpp)
target_include_directories(pathmpc_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pathmpc_scenario
  PUBLIC pathmpc::pathmpc pathmpc_instances fmt::fmt
  PRIVATE nlohmann_json::nlohmann_json pathmpc_warnings)

# Scenario -> controller + plant -> closed-loop run, metrics, summary, log (and plot.hpp).
add_library(pathmpc_runner STATIC runner.cpp)
target_link_libraries(pathmpc_runner
  PUBLIC pathmpc_scenario
  PRIVATE nlohmann_json::nlohmann_json pathmpc_warnings)

add_executable(pathmpc-sim pathmpc_sim.cpp)
target_link_libraries(pathmpc-sim PRIVATE pathmpc_runner pathmpc_warnings)
install(TARGETS pathmpc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Checks pathmpc-sim's output against the thesis's requirements (thesis_requirements.hpp); used
# by the ctests below, not installed.
if(PATHMPC_BUILD_TESTS)
  add_executable(pathmpc-thesis-check thesis_check.cpp)
  target_link_libraries(pathmpc-thesis-check PRIVATE pathmpc::pathmpc pathmpc_instances fmt::fmt
                                                     nlohmann_json::nlohmann_json pathmpc_warnings)
endif()

# ---- tests: pathmpc-sim on the example scenarios and on bad input ------------------------------
if(PATHMPC_BUILD_TESTS)
  find_program(PATHMPC_GNUPLOT gnuplot)
  set(_expect_plot OFF)
  if(PATHMPC_GNUPLOT)
    set(_expect_plot ON)
  endif()
  set(_scenarios ${PROJECT_SOURCE_DIR}/examples/scenarios)
  set(_data ${CMAKE_CURRENT_SOURCE_DIR}/test_data)
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/sim_tests)

  # pathmpc_sim_test(NAME <name> ARGS <a|b|..> RC <code> [STDERR <regex>] [CHECKS <c|c|..>] [RUN])
  # RUN: a real run; it gets --out and its files and plot are checked.
  function(pathmpc_sim_test)
    cmake_parse_arguments(T "RUN" "NAME;ARGS;RC;STDERR;CHECKS" "" ${ARGN})
    set(_defs -DSIM=$<TARGET_FILE:pathmpc-sim> -DEXPECT_RC=${T_RC})
    set(_args "${T_ARGS}")
    if(T_RUN)
      set(_args "${_args}|--out|${_work}/${T_NAME}|--quiet")
      list(APPEND _defs -DOUT=${_work}/${T_NAME} -DEXPECT_PLOT=${_expect_plot})
    endif()
    list(APPEND _defs "-DARGS=${_args}")
    if(T_STDERR)
      list(APPEND _defs "-DEXPECT_STDERR=${T_STDERR}")
    endif()
    if(T_CHECKS)
      list(APPEND _defs "-DCHECKS=${T_CHECKS}")
    endif()
    add_test(NAME pathmpc_sim:${T_NAME}
      COMMAND ${CMAKE_COMMAND} ${_defs} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_sim.cmake)
    set_tests_properties(pathmpc_sim:${T_NAME} PROPERTIES LABELS tool TIMEOUT 300)
  endfunction()

  # The thesis's requirements on the scenario runs (thresholds: thesis_requirements.hpp, shared
  # with tests/test_closed_loop.cpp). pathmpc_thesis_check(NAME <name> RUNS <run..> ARGS <a..>):
  # pathmpc-thesis-check ARGS followed by the output folders of the pathmpc_sim:<run> tests, which
  # run first (ctest fixtures, so that -R on the check alone runs them too).
  function(pathmpc_thesis_check)
    cmake_parse_arguments(T "" "NAME" "RUNS;ARGS" ${ARGN})
    set(_dirs "")
    set(_fixtures "")
    foreach(_run IN LISTS T_RUNS)
      list(APPEND _dirs ${_work}/${_run})
      list(APPEND _fixtures sim_${_run})
      set_tests_properties(pathmpc_sim:${_run} PROPERTIES FIXTURES_SETUP sim_${_run})
    endforeach()
    add_test(NAME pathmpc_sim:${T_NAME}:thesis
      COMMAND pathmpc-thesis-check ${T_ARGS} ${_dirs})
    set_tests_properties(pathmpc_sim:${T_NAME}:thesis PROPERTIES
      FIXTURES_REQUIRED "${_fixtures}" LABELS tool TIMEOUT 60)
  endfunction()
  # The steering lag declared (0.1 s) but the plant's twice as slow, with the measured wheel angle
  # given to the controller at every step: still no collision.
  pathmpc_sim_test(RUN NAME lag_mismatch_measured RC 0
    ARGS "${_scenarios}/thesis_obstacles.json|--set|vehicle.steer_time_constant_s=0.1|--set|plant.vehicle.steer_time_constant_s=0.2|--set|simulation.measure_steering=true"
    CHECKS "collisions==0|road_departure==false|min_clearance_m>=0")

  # tau = 0 reproduces the results of the model without the actuator lag (commit d56ef1b) bit for
  # bit, and longitudinal control off those of the lateral-only controller (commit 6b466a8): the
  # SHA-256 of each run's log without its timing columns (check_log_digest.cmake without
  # EXPECT_SHA256 prints it). The log's speed and acceleration columns came with the
  # longitudinal issue; the digests of the earlier columns alone are unchanged from 6b466a8.
  # The QP solver (A x over sorted rows, x from the stored L^-T, multipliers updated along
  # the dual step) rounds differently: the digests were made again with it (branch issue16),
  # its logs differing from main's (6712e1c) in the last digits only; and again for its screened
  # row values and R solves with the stored reciprocals of R's diagonal (logs within 6.3e-10
  # relative of 6a794e7's in thesis_obstacles, 2.8e-11 in thesis_moving, the summaries equal).
  # Then frenet_to_pose() from the path's unit tangent and wrap_angle() without the fmod round trip
  # for an angle in range (logs within 3.2e-10 relative of the previous ones, the summaries equal).
  # They pin this platform's floating
  # point (x86-64, g++ 12, the default preset's flags), so the sanitizer build skips them
  # (label regression).
  function(pathmpc_log_digest_test NAME ARGS SHA256)
    add_test(NAME pathmpc_sim:regression_${NAME}
      COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:pathmpc-sim> "-DARGS=${ARGS}"
              -DOUT=${_work}/regression_${NAME} -DEXPECT_SHA256=${SHA256}
              -P ${CMAKE_CURRENT_SOURCE_DIR}/check_log_digest.cmake)
    set_tests_properties(pathmpc_sim:regression_${NAME} PROPERTIES LABELS "tool;regression"
      TIMEOUT 120)
  endfunction()
  pathmpc_log_digest_test(thesis_obstacles ${_scenarios}/thesis_obstacles.json
    bb0a96b030520b62993528a8a7d71e3bca34e1f665bd1caad65bd0493ac024ff)
  pathmpc_log_digest_test(thesis_track ${_scenarios}/thesis_track_0.4.json
    189ec1729d5efe9fb0ff897f0372c211b517b1a279b419b20b8c977672b88828)
  pathmpc_log_digest_test(thesis_moving ${_scenarios}/thesis_linearisation_moving.json
    534fcd9513f784e038a78bdd4a793f446cc83b5f32edbc04978493af73033683)
  pathmpc_log_digest_test(thesis_fig9 ${_scenarios}/thesis_fig9_obstacles.json
    45858f4b69e714abec30c4e05b314fe965000a742e4442ee05b0884988d0b31f)
  pathmpc_log_digest_test(curved_preview ${_scenarios}/montecarlo_ideal_22.json
    c1d9940b8287dfa5239019f19feffffd511a74944a5b2e602202d77c43ac919a)
  pathmpc_log_digest_test(exact_moving_delay
    "${_scenarios}/thesis_obstacles.json|--set|controller.linearisation=moving|--set|controller.discretisation=exact|--set|controller.delay_steps=2|--set|plant.delay_steps=2"
    4f36f240eac6a99f3fd9c2e2ec0e6478f75963614a7631d642a1268bdb916bb8)

  # Renamed keys (the previous release's names, tools/test_data/renamed_keys.json is
  # thesis_obstacles.json as it was) still work, each with a warning on stderr, and give the same
  # run as the new keys: the log's digest is regression_thesis_obstacles's.
  add_test(NAME pathmpc_sim:renamed_keys_same_run
    COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:pathmpc-sim> -DARGS=${_data}/renamed_keys.json
            -DOUT=${_work}/renamed_keys_same_run
            -DEXPECT_SHA256=bb0a96b030520b62993528a8a7d71e3bca34e1f665bd1caad65bd0493ac024ff
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_log_digest.cmake)
  set_tests_properties(pathmpc_sim:renamed_keys_same_run PROPERTIES LABELS "tool;regression"
    TIMEOUT 120)
  pathmpc_sim_test(RUN NAME renamed_keys_warn RC 0
    ARGS "${_data}/renamed_keys.json|--set|controller.max_qp_iterations=400|--set|simulation.noise.seed=3"
    STDERR "renamed_keys.json: warning: controller.max_steer_step_rad is deprecated: it is controller.max_steer_increment_deg \\(in degrees\\) now; the old key will be removed in the next release\n.*warning: simulation.noise.e_y_m is deprecated: it is plant.noise_lateral_m now.*warning: --set controller.max_qp_iterations is deprecated: it is controller.qp.max_iterations now"
    CHECKS "completed==true|collisions==0")
  # docs/scenario-format.md's settings tables are the settings structs' own (generated).
  add_test(NAME docs:scenario_settings_tables
    COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:pathmpc-sim>
            -DDOC=${PROJECT_SOURCE_DIR}/docs/scenario-format.md
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_settings_docs.cmake)
  set_tests_properties(docs:scenario_settings_tables PROPERTIES LABELS "docs;tool" TIMEOUT 60)

  # --set values: pi/90, pi/80 and pi/30 [rad] per step, in degrees (each read back as exactly
  # that many radians).
  set(_pi90 2)
  set(_pi80 2.25)
  set(_pi30 6)

  # Recovery from +-0.4 m (thesis Fig. 7): requirement (1).
  pathmpc_sim_test(RUN NAME thesis_track_plus RC 0 ARGS ${_scenarios}/thesis_track_0.4.json
    CHECKS "collisions==0|max_abs_e_y_m<=0.4001|min_clearance_m==null|max_clearance_m==null|road_departure==false|min_road_margin_m>0")
  pathmpc_sim_test(RUN NAME thesis_track_minus RC 0 ARGS ${_scenarios}/thesis_track_-0.4.json
    CHECKS "max_clearance_m==null")
  pathmpc_thesis_check(NAME thesis_track_plus RUNS thesis_track_plus ARGS recovery)
  pathmpc_thesis_check(NAME thesis_track_minus RUNS thesis_track_minus ARGS recovery)

  # The steering weight Q4 (thesis Fig. 6): 0 oscillates, 0.5 settles slowly, against 0.1.
  pathmpc_sim_test(RUN NAME thesis_fig6_sweep RC 0 ARGS ${_scenarios}/thesis_fig6_sweep.json
    CHECKS "completed==true|collisions==0")
  pathmpc_sim_test(RUN NAME thesis_fig6_q4_0 RC 0
    ARGS "${_scenarios}/thesis_fig6_sweep.json|--set|controller.weights.steer=0")
  pathmpc_sim_test(RUN NAME thesis_fig6_q4_0.5 RC 0
    ARGS "${_scenarios}/thesis_fig6_sweep.json|--set|controller.weights.steer=0.5")
  pathmpc_thesis_check(NAME thesis_fig6 ARGS steering-weight
    RUNS thesis_fig6_q4_0 thesis_fig6_sweep thesis_fig6_q4_0.5)

  # Three obstacles (thesis Figs. 9, 10): requirement (2) with the tuned weights (the demo) and
  # with the thesis's obstacle weights at Np 35, du_max pi/60 and pi/90.
  pathmpc_sim_test(RUN NAME thesis_obstacles RC 0 ARGS ${_scenarios}/thesis_obstacles.json
    CHECKS "name==thesis-obstacles|steps>300|obstacles.0.side==right|obstacles.1.side==left|plot==trajectory.png")
  pathmpc_sim_test(RUN NAME thesis_fig9_obstacles RC 0
    ARGS ${_scenarios}/thesis_fig9_obstacles.json CHECKS "name==thesis-fig9-obstacles")
  pathmpc_sim_test(RUN NAME thesis_fig9_obstacles_pi90 RC 0
    ARGS "${_scenarios}/thesis_fig9_obstacles.json|--set|controller.max_steer_increment_deg=${_pi90}")
  pathmpc_thesis_check(NAME thesis_obstacles RUNS thesis_obstacles ARGS obstacles)
  pathmpc_thesis_check(NAME thesis_fig9_obstacles RUNS thesis_fig9_obstacles ARGS obstacles)
  pathmpc_thesis_check(NAME thesis_fig9_obstacles_pi90 RUNS thesis_fig9_obstacles_pi90
    ARGS obstacles)
  # A steering offset of +-2 deg in the plant, the disturbance estimator on (docs/formulation.md
  # §20): requirement (2) of the thesis still holds (every clearance within [0, 0.07] m).
  foreach(_bias IN ITEMS 2 -2)
    pathmpc_sim_test(RUN NAME thesis_obstacles_bias_${_bias} RC 0
      ARGS "${_scenarios}/thesis_obstacles.json|--set|plant.steer_offset_deg=${_bias}|--set|controller.disturbance=true"
      CHECKS "collisions==0|road_departure==false|min_clearance_m>=0")
    pathmpc_thesis_check(NAME thesis_obstacles_bias_${_bias} RUNS thesis_obstacles_bias_${_bias}
      ARGS obstacles)
    pathmpc_sim_test(RUN NAME thesis_fig9_obstacles_bias_${_bias} RC 0
      ARGS "${_scenarios}/thesis_fig9_obstacles.json|--set|plant.steer_offset_deg=${_bias}|--set|controller.disturbance=true"
      CHECKS "collisions==0|road_departure==false|min_clearance_m>=0")
    pathmpc_thesis_check(NAME thesis_fig9_obstacles_bias_${_bias}
      RUNS thesis_fig9_obstacles_bias_${_bias} ARGS obstacles)
  endforeach()
  # Model mismatch, delay and noise: no collision (of the body or the reference point) only.
  pathmpc_sim_test(RUN NAME thesis_obstacles_robust RC 0
    ARGS ${_scenarios}/thesis_obstacles_robust.json
    CHECKS "completed==true|collisions==0|reference_point_collisions==0|road_departure==false")

  # Fixed vs moving linearisation (thesis Fig. 11): both meet requirement (2) at pi/60; at
  # pi/80 and pi/30 the moving one meets every requirement that the fixed one meets.
  pathmpc_sim_test(RUN NAME thesis_linearisation_fixed RC 0
    ARGS ${_scenarios}/thesis_linearisation_fixed.json CHECKS "name==thesis-linearisation-fixed")
  pathmpc_sim_test(RUN NAME thesis_linearisation_moving RC 0
    ARGS ${_scenarios}/thesis_linearisation_moving.json CHECKS "name==thesis-linearisation-moving")
  pathmpc_thesis_check(NAME thesis_linearisation_fixed RUNS thesis_linearisation_fixed
    ARGS obstacles)
  pathmpc_thesis_check(NAME thesis_linearisation_moving RUNS thesis_linearisation_moving
    ARGS obstacles)
  # At pi/30 per 0.05 s the plant's servo must allow 120 deg/s, as in the unit test
  # (test_closed_loop.cpp (4)): with the scenario's 60 deg/s it lags the commands the controller's
  # model assumes, and the body, bounded tightly, grazes obstacles by millimetres.
  set(_servo_pi80 60)
  set(_servo_pi30 120)
  foreach(_du pi80 pi30)
    foreach(_lin fixed moving)
      pathmpc_sim_test(RUN NAME thesis_linearisation_${_lin}_${_du} RC 0
        ARGS "${_scenarios}/thesis_linearisation_${_lin}.json|--set|controller.max_steer_increment_deg=${_${_du}}|--set|vehicle.max_steer_rate_deg_s=${_servo_${_du}}")
    endforeach()
    pathmpc_thesis_check(NAME thesis_linearisation_${_du} ARGS no-worse obstacles
      RUNS thesis_linearisation_fixed_${_du} thesis_linearisation_moving_${_du})
  endforeach()

  # The lap of Monza at constant speed (1:10, five obstacles, the track edges bounding the
  # corridor): completed, no collision of the body or of the reference point, every body corner
  # between the track edges, the median step within the 50 ms sample.
  pathmpc_sim_test(RUN NAME race_monza RC 0 ARGS ${_scenarios}/race_monza.json
    CHECKS "steps>11000|max_abs_e_y_m<0.3|road_departure==false")
  # ds = 0.4 m exceeds each inflated obstacle (0.24 m): they lie between stage points.
  # Monte Carlo regressions (ideal class, seeds 22 and 1735; docs/reliability.md): between two
  # obstacles the plan steered back to the path and met the second too late (the horizon is
  # 0.67 m at 0.38 m/s), and the body left the road by 0.044 / 0.013 m. The preview
  # (docs/formulation.md §12) keeps the car on the passing side; without it seed 22's returns.
  foreach(_seed 22 1735)
    pathmpc_sim_test(RUN NAME montecarlo_ideal_${_seed} RC 0
      ARGS ${_scenarios}/montecarlo_ideal_${_seed}.json
      CHECKS "completed==true|collisions==0|road_departure==false")
  endforeach()
  pathmpc_sim_test(RUN NAME montecarlo_ideal_22_no_preview RC 1
    ARGS "${_scenarios}/montecarlo_ideal_22.json|--set|controller.corridor.preview_distance_m=0"
    CHECKS "road_departure==true")
  # Monte Carlo findings (dynamic class, --vehicle full; docs/reliability.md, "The dynamic
  # classes"): passing an obstacle in a bend at 11-16 m/s, the plan runs the body along a road
  # edge, which the body constraints bound at 3 points per side at the stage points (1.1-1.6 m
  # apart at Ts 0.1 s), with no margin to road edges and softly; a body corner crosses the edge
  # by 0.4-17 mm (never the rear axle, never an obstacle). Not the tyres: with the kinematic
  # plant and model the same scenes cross too (seed 675: 1.8 mm; seed 1654: 43 mm, where the
  # plan is relaxed for 55 steps braking into the bend at the lateral limit). Recorded as they
  # are (exit 1, as written by the generator before it set a road margin); in three of them 6
  # body points per side keep the body inside.
  foreach(_scene full_675 full_mf_179 full_mf_316)
    pathmpc_sim_test(RUN NAME montecarlo_dynamic_${_scene} RC 1
      ARGS ${_scenarios}/montecarlo_dynamic_${_scene}.json
      CHECKS "completed==true|collisions==0|road_departure==true|min_road_margin_m>-0.01|reference_point_road_departure==false")
    pathmpc_sim_test(RUN NAME montecarlo_dynamic_${_scene}_body_points_6 RC 0
      ARGS "${_scenarios}/montecarlo_dynamic_${_scene}.json|--set|controller.body_points_per_side=6"
      CHECKS "completed==true|collisions==0|road_departure==false|min_road_margin_m>0.03")
  endforeach()
  pathmpc_sim_test(RUN NAME montecarlo_dynamic_full_1654 RC 1
    ARGS ${_scenarios}/montecarlo_dynamic_full_1654.json
    CHECKS "completed==true|collisions==0|road_departure==true|min_road_margin_m>-0.02|reference_point_road_departure==false")
  pathmpc_sim_test(RUN NAME montecarlo_dynamic_full_1654_kinematic RC 1
    ARGS "${_scenarios}/montecarlo_dynamic_full_1654.json|--set|plant.model=kinematic|--set|controller.model=kinematic"
    CHECKS "completed==true|collisions==0|road_departure==true|min_road_margin_m>-0.06")
  # With controller.road_margin_m 0.1 (the full-size generator's since) all four stay on the
  # road, with 44-95 mm to spare.
  foreach(_scene full_675 full_mf_179 full_mf_316 full_1654)
    pathmpc_sim_test(RUN NAME montecarlo_dynamic_${_scene}_road_margin RC 0
      ARGS "${_scenarios}/montecarlo_dynamic_${_scene}.json|--set|controller.road_margin_m=0.1"
      CHECKS "completed==true|collisions==0|road_departure==false|min_road_margin_m>0.02")
  endforeach()
  pathmpc_sim_test(RUN NAME high_speed_short_obstacles RC 0
    ARGS ${_scenarios}/high_speed_short_obstacles.json
    CHECKS "completed==true|collisions==0|min_clearance_m>0|reference_point_collisions==0|reference_point_min_clearance_m>0|road_departure==false")
  pathmpc_thesis_check(NAME race_monza RUNS race_monza ARGS race)
  # Longitudinal control (tests/test_longitudinal.cpp has the same cases in code): a road blocked
  # across its width ends in a safe stop (exit 0) beyond the safety margin but within 0.1 m of it,
  # without a swerve; from rest through the three thesis obstacles; a lap of Monza at full scale
  # from rest at 20 m/s cruise within the lateral-acceleration limit (4 m/s^2, 5 % for the
  # linearised rows). The lap takes about 5 s; the sanitizer preset skips it with the unit tests'
  # laps (label lap).
  pathmpc_sim_test(RUN NAME longitudinal_blocked_road RC 0
    ARGS ${_scenarios}/longitudinal_blocked_road.json
    CHECKS "outcome==stopped|collisions==0|road_departure==false|stop_clearance_m>=0.01|stop_clearance_m<0.11|max_abs_e_y_m<0.01")
  pathmpc_sim_test(RUN NAME longitudinal_from_rest RC 0
    ARGS ${_scenarios}/longitudinal_from_rest.json
    CHECKS "outcome==completed|collisions==0|road_departure==false|min_speed_m_s<=0.001|max_speed_m_s<=1.02")
  pathmpc_sim_test(RUN NAME longitudinal_monza_full RC 0
    ARGS ${_scenarios}/longitudinal_monza_full.json
    CHECKS "outcome==completed|collisions==0|road_departure==false|peak_lat_accel_m_s2<=4.2")
  set_tests_properties(pathmpc_sim:longitudinal_monza_full PROPERTIES LABELS "tool;lap;long")
  # The dynamic model against the single-track plant: the first 1.5 km of Monza from rest at a
  # 20 m/s cruise (the kinematic model on the same run: 0.58 m).
  pathmpc_sim_test(RUN NAME dynamic_monza_bmw RC 0
    ARGS ${_scenarios}/dynamic_monza_bmw.json
    CHECKS "outcome==completed|collisions==0|road_departure==false|max_abs_e_y_m<0.05|peak_grip_usage<1")
  # --set sweeps a key without another file.
  pathmpc_sim_test(RUN NAME set_override RC 0
    ARGS "${_scenarios}/thesis_track_0.4.json|--set|controller.weights.steer=0.1|--set|name=\"swept\""
    CHECKS "name==swept|completed==true")
  # Exit 1: did not complete (time limit) / collided (Np 10 at 0.0175 rad, 1.0027 deg, per step:
  # the obstacle is seen too late to steer around; the thesis's Np 25 at pi/90 now avoids all three
  # with the body constraints; at exactly 1 deg the body just clears them).
  pathmpc_sim_test(RUN NAME not_completed RC 1
    ARGS "${_scenarios}/thesis_track_0.4.json|--set|simulation.max_time_s=1"
    CHECKS "completed==false|termination==max_time reached")
  pathmpc_sim_test(RUN NAME collision RC 1
    ARGS "${_scenarios}/thesis_obstacles.json|--set|controller.horizon=10|--set|controller.max_steer_increment_deg=1.0026761414789407"
    CHECKS "completed==true|collisions>0|min_clearance_m<0|reference_point_collisions>0|reference_point_min_clearance_m<0")
  # Exit 1 from the body alone: its front left corner starts 0.015 m into an obstacle (along x;
  # 0.02 across) that the rear-axle centre, 0.28 m from the obstacle inflated by w/2, never
  # reaches: a collision by the body, none by the reference point.
  pathmpc_sim_test(RUN NAME body_collision_at_start RC 1
    ARGS ${_scenarios}/body_collision_at_start.json
    CHECKS "collisions>=1|obstacles.0.clearance_m<-0.01|reference_point_collisions==0")
  # Exit 1 from the body leaving the road: the left edge at 0.45 m, the start at e_y 0.4 puts the
  # left corners 0.05 m beyond it while the rear-axle centre stays inside (the run completes).
  pathmpc_sim_test(RUN NAME body_road_departure RC 1
    ARGS "${_scenarios}/thesis_track_0.4.json|--set|road.left_m=0.45"
    CHECKS "completed==true|collisions==0|road_departure==true|min_road_margin_m<-0.049|reference_point_road_departure==false")

  # Exit 2: bad scenario files and bad arguments, each with its message.
  pathmpc_sim_test(NAME bad_unknown_key RC 2 ARGS ${_data}/unknown_key.json
    STDERR "unknown_key.json: controller.horizn: unknown key \\(expected one of: sample_time_s, horizon")
  pathmpc_sim_test(NAME bad_wrong_type RC 2 ARGS ${_data}/wrong_type.json
    STDERR "wrong_type.json: controller.horizon: expected an integer, got a string \"25\"")
  pathmpc_sim_test(NAME bad_out_of_range RC 2 ARGS ${_data}/out_of_range.json
    STDERR "out_of_range.json: controller.horizon: must be in \\[1, 100\\] \\(limits::max_horizon\\), got 0")
  pathmpc_sim_test(NAME bad_missing_file RC 2 ARGS ${_data}/no_such_scenario.json
    STDERR "cannot open scenario file '[^']*no_such_scenario.json'")
  pathmpc_sim_test(NAME bad_malformed_csv RC 2 ARGS ${_data}/malformed_csv.json
    STDERR "path.csv: [^\n]*malformed.csv:3: column 2 \\(y\\) is not a number: 'abc'")
  pathmpc_sim_test(NAME bad_missing_csv RC 2 ARGS ${_data}/missing_csv.json
    STDERR "path.csv: cannot open path file '[^']*no_such_track.csv'")
  pathmpc_sim_test(NAME bad_invalid_json RC 2 ARGS ${_data}/invalid_json.json
    STDERR "invalid JSON: parse error at line 3")
  pathmpc_sim_test(NAME bad_set_value RC 2
    ARGS "${_scenarios}/thesis_track_0.4.json|--set|controller.linearisation=ltv"
    STDERR "controller.linearisation: must be \"fixed\" or \"moving\", got \"ltv\"")
  pathmpc_sim_test(NAME bad_no_arguments RC 2 ARGS "" STDERR "no scenario file given")
  pathmpc_sim_test(NAME bad_unknown_option RC 2
    ARGS "${_scenarios}/thesis_track_0.4.json|--fast" STDERR "unknown option '--fast'")
  pathmpc_sim_test(NAME bad_two_files RC 2 ARGS "${_data}/a.json|${_data}/b.json"
    STDERR "more than one scenario file")
  pathmpc_sim_test(NAME help RC 0 ARGS "--help")

  # Inputs that fuzzing found to crash pathmpc-sim: each exits 2 naming the key.
  pathmpc_sim_test(NAME bad_number_out_of_range RC 2 ARGS ${_data}/number_out_of_range.json
    STDERR "number_out_of_range.json: obstacles\\[1\\].y_m: number out of range: number overflow parsing '1e400'")
  pathmpc_sim_test(NAME bad_set_number_out_of_range RC 2
    ARGS "${_scenarios}/thesis_track_0.4.json|--set|speed_m_s=1e309"
    STDERR "speed_m_s: number out of range: number overflow parsing '1e309'")
  pathmpc_sim_test(NAME bad_duplicate_key RC 2 ARGS ${_data}/duplicate_key.json
    STDERR "duplicate_key.json: obstacles\\[1\\].x_m: duplicate key")
  # 100,000 nested '[' under a key of the wrong type (200 KB): it used to overflow the stack.
  string(REPEAT "[" 100000 _open)
  string(REPEAT "]" 100000 _close)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/deep_nesting.json "{\"name\": ${_open}${_close}}\n")
  pathmpc_sim_test(NAME bad_deep_nesting RC 2 ARGS ${CMAKE_CURRENT_BINARY_DIR}/deep_nesting.json
    STDERR "deep_nesting.json: name: nested more than 16 levels deep")
  # A scenario or path file that never ends (/dev/zero) stops at the 64 MiB read
  # limit with an error naming it, instead of filling the memory.
  if(EXISTS /dev/zero)
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/dev_zero_csv.json "{\"path\": {\"csv\": \"/dev/zero\"}}\n")
    pathmpc_sim_test(NAME bad_dev_zero_scenario RC 2 ARGS /dev/zero
      STDERR "scenario file '/dev/zero': larger than 67108864 bytes")
    pathmpc_sim_test(NAME bad_dev_zero_csv RC 2 ARGS ${CMAKE_CURRENT_BINARY_DIR}/dev_zero_csv.json
      STDERR "path.csv: /dev/zero: larger than 67108864 bytes")
  endif()
  find_program(PATHMPC_SH sh)
  if(PATHMPC_SH)
    add_test(NAME pathmpc_sim:hardening_bytes_and_names
      COMMAND ${PATHMPC_SH} ${CMAKE_CURRENT_SOURCE_DIR}/check_sim_hardening.sh
        $<TARGET_FILE:pathmpc-sim> ${_scenarios}/thesis_track_0.4.json ${_work}/hardening)
    set_tests_properties(pathmpc_sim:hardening_bytes_and_names PROPERTIES LABELS tool TIMEOUT 300
      PASS_REGULAR_EXPRESSION "all hardening checks passed")
  endif()
endif()

# ---- pathmpc-montecarlo (begin)
# Seeded random closed-loop scenes per plant-mismatch class (docs/montecarlo.md). The library is
# separate from the command so that bindings can script the generator and the runner.
find_package(Threads REQUIRED)
add_library(pathmpc_montecarlo STATIC montecarlo_scene.cpp montecarlo_output.cpp)
target_link_libraries(pathmpc_montecarlo
  PUBLIC pathmpc_runner Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json pathmpc_warnings)

add_executable(pathmpc-montecarlo montecarlo.cpp)
target_link_libraries(pathmpc-montecarlo PRIVATE pathmpc_montecarlo pathmpc_warnings)
install(TARGETS pathmpc-montecarlo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(PATHMPC_BUILD_TESTS)
  set(_mc_work ${CMAKE_CURRENT_BINARY_DIR}/montecarlo_tests)
  # pathmpc_mc_test(<name> <mode> [RC <n>] [STDERR <regex>] [SUMMARY <regex>] [CSV <regex>]
  #                 ARGS <a|b|..>): SUMMARY and CSV must each match a line of its file
  function(pathmpc_mc_test name mode)
    cmake_parse_arguments(T "" "RC;STDERR;SUMMARY;CSV;ARGS" "" ${ARGN})
    set(_defs -DMC=$<TARGET_FILE:pathmpc-montecarlo> -DSIM=$<TARGET_FILE:pathmpc-sim>
      -DMODE=${mode} -DWORK=${_mc_work}/${name} "-DARGS=${T_ARGS}")
    if(DEFINED T_RC)
      list(APPEND _defs -DEXPECT_RC=${T_RC})
    endif()
    if(T_STDERR)
      list(APPEND _defs "-DEXPECT_STDERR=${T_STDERR}")
    endif()
    if(T_SUMMARY)
      list(APPEND _defs "-DEXPECT_SUMMARY=${T_SUMMARY}")
    endif()
    if(T_CSV)
      list(APPEND _defs "-DEXPECT_CSV=${T_CSV}")
    endif()
    add_test(NAME pathmpc_montecarlo:${name}
      COMMAND ${CMAKE_COMMAND} ${_defs} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_montecarlo.cmake)
    set_tests_properties(pathmpc_montecarlo:${name} PROPERTIES LABELS tool TIMEOUT 300)
  endfunction()

  # What holds in the ideal class: no body collision and no body corner off the road in
  # seeded scenes (2,000 in docs/reliability.md), nor anything else: 50 in the test preset, 200
  # in the long one (about 10 s). docs/montecarlo.md.
  set(_pathmpc_clean "body_collision,reference_collision,road_departure,reference_road_departure,nan,incomplete,error")
  pathmpc_mc_test(ideal_sample run RC 0
    ARGS "--scenes|50|--classes|ideal|--seed|1|--jobs|2|--quiet|--fail-on|${_pathmpc_clean}")
  pathmpc_mc_test(ideal_sample_200 run RC 0
    ARGS "--scenes|200|--classes|ideal|--seed|1|--jobs|2|--quiet|--fail-on|${_pathmpc_clean}")
  # With the steering lag (0.03-0.1 s) and dead time (0-2 steps) declared to the controller:
  # the same (2,000 in docs/reliability.md).
  pathmpc_mc_test(lag_sample run RC 0
    ARGS "--scenes|50|--classes|lag|--seed|1|--jobs|2|--quiet|--fail-on|${_pathmpc_clean}")
  pathmpc_mc_test(lag_sample_200 run RC 0
    ARGS "--scenes|200|--classes|lag|--seed|1|--jobs|2|--quiet|--fail-on|${_pathmpc_clean}")
  set_tests_properties(pathmpc_montecarlo:ideal_sample_200 pathmpc_montecarlo:lag_sample_200
    PROPERTIES LABELS "tool;long")
  # Obstacles and road closures that appear ahead, from well beyond the braking distance to
  # inside it: no collision where a stop exists, an impact no faster than braking at
  # max_decel from the first step (+ 0.05 m/s) and emergency_braking where none does, no body
  # corner off the road, in 200 scenes (2,000 in docs/reliability.md).
  # Regression scenes of the stop in the body's lane (docs/reliability.md, "The accel_lag
  # classes"): accel_lag seed 515 (two boxes across a curve, the gap between them in the lane)
  # stopped 3 cm short while a box beside the lane counted as ahead; surprise seed 1440 braked
  # at max_decel from the first step and touched at 0.12 m/s, over a bound without a distance
  # allowance (0.097 m/s).
  pathmpc_mc_test(accel_lag_515 run RC 0 SUMMARY "\"scenes_outside_2cm\": 0,?$"
    ARGS "--scenes|1|--classes|accel_lag|--seed|515|--jobs|1|--quiet|--fail-on|body_collision,error")
  pathmpc_mc_test(surprise_1440 run RC 0
    ARGS "--scenes|1|--classes|surprise|--seed|1440|--jobs|1|--quiet|--fail-on|surprise_failure,error")
  pathmpc_mc_test(surprise_sample run RC 0
    ARGS "--scenes|200|--classes|surprise|--seed|1|--jobs|2|--quiet|--fail-on|surprise_failure,road_departure,reference_road_departure,nan,error")
  # The dynamic classes (the single-track plant at speed, longitudinal control): with the
  # dynamic model no body collision, no body corner off the road, nor anything else, in a few
  # scenes of each vehicle size (2,500 in docs/reliability.md); with the kinematic model the
  # same scenes leave the road (small seed 3: the rear axle slips outward in a swerve).
  pathmpc_mc_test(dynamic_small_sample run RC 0
    ARGS "--scenes|6|--classes|dynamic|--vehicle|small|--seed|1|--jobs|2|--quiet|--fail-on|body_collision,reference_collision,road_departure,reference_road_departure,nan,incomplete,error,unusable_status")
  pathmpc_mc_test(dynamic_full_sample run RC 0
    ARGS "--scenes|4|--classes|dynamic|--vehicle|full|--tyre|magic_formula|--seed|1|--jobs|2|--quiet|--fail-on|body_collision,reference_collision,road_departure,reference_road_departure,nan,incomplete,error,unusable_status")
  pathmpc_mc_test(dynamic_kinematic_departs run RC 1 STDERR "--fail-on road_departure: 1 scene\\(s\\), e.g. dynamic_kinematic:3"
    ARGS "--scenes|3|--classes|dynamic_kinematic|--vehicle|small|--seed|1|--jobs|2|--quiet|--fail-on|road_departure")
  pathmpc_mc_test(dynamic_deterministic deterministic
    ARGS "--scenes|2|--classes|dynamic,dynamic_kinematic|--vehicle|full|--seed|5")
  pathmpc_mc_test(dynamic_replay replay
    ARGS "--write-scenario|2|--classes|dynamic,dynamic_kinematic|--vehicle|full|--tyre|magic_formula")
  pathmpc_mc_test(bad_vehicle run RC 2 STDERR "--vehicle: expected small or full, got 'huge'"
    ARGS "--vehicle|huge")
  pathmpc_mc_test(bad_tyre run RC 2 STDERR "--tyre: expected linear or magic_formula, got 'brush'"
    ARGS "--tyre|brush")
  # The disturbance classes (docs/reliability.md, "The disturbance classes"): a steering offset
  # of 0.5-3 deg in the plant (bias), the delay class's plant delay declared or not; they run,
  # record their scenes (the offset, the estimator), and --estimator on is accepted and written
  # into both outputs.
  pathmpc_mc_test(disturbance_classes_sample run RC 0
    CSV "^bias,1,.*,-?(0\\.[5-9]|[12]\\.|3\\.0)[0-9]*,off$" SUMMARY "^ *\"estimator\": \"off\",$"
    ARGS "--scenes|3|--classes|bias,delay_declared,delay_undeclared|--seed|1|--jobs|2|--quiet|--fail-on|nan,error")
  pathmpc_mc_test(estimator_recorded run RC 0
    CSV "^ideal,1,.*,0\\.000000,on$" SUMMARY "^ *\"estimator\": \"on\",$"
    ARGS "--scenes|1|--classes|ideal|--estimator|on|--quiet|--fail-on|nan,error")
  # Regression scenes of the estimator's design (docs/reliability.md, "The disturbance classes"):
  # lag_unmodelled seeds 1817 and 554 collided (by 0.100 and 0.089 m) with an estimator frozen at
  # low speed only, which learned a swerve's unmodelled lag as a steering offset; clear without
  # the estimator (0.009 and 0.021 m) and with the manoeuvre freeze.
  foreach(_seed IN ITEMS 1817 554)
    pathmpc_mc_test(estimator_lag_unmodelled_${_seed} run RC 0
      ARGS "--scenes|1|--classes|lag_unmodelled|--seed|${_seed}|--estimator|on|--quiet|--fail-on|body_collision,road_departure,nan,error")
  endforeach()
  pathmpc_mc_test(disturbance_deterministic deterministic
    ARGS "--scenes|3|--classes|bias,delay_declared,delay_undeclared|--seed|40")
  pathmpc_mc_test(bad_estimator run RC 2 STDERR "--estimator: expected off or on, got 'yes'"
    ARGS "--estimator|yes")
  pathmpc_mc_test(bad_steer_offset run RC 2
    STDERR "--steer-offset: must satisfy 0 <= MIN <= MAX <= 10, got 0.5,20"
    ARGS "--steer-offset|0.5,20")
  pathmpc_mc_test(deterministic deterministic
    ARGS "--scenes|6|--classes|ideal,delay,noise|--seed|100")
  pathmpc_mc_test(replay replay ARGS "--write-scenario|7")
  # --fail-on fails the run: 2.5 m/s with a 1-stage horizon cannot avoid six obstacles (with 3
  # stages the body constraints, which see the obstacle from the front bumper, avoid most).
  pathmpc_mc_test(fail_on_shows run RC 1 STDERR "--fail-on body_collision: 3 scene"
    ARGS "--scenes|3|--classes|ideal|--quiet|--obstacles|6,6|--speed|2.5,2.5|--horizon|1|--fail-on|body_collision")
  pathmpc_mc_test(bad_option run RC 2 STDERR "--fast: unknown option" ARGS "--fast")
  pathmpc_mc_test(bad_range run RC 2 STDERR "--speed: expected MIN,MAX, got '0.5'"
    ARGS "--speed|0.5")
  pathmpc_mc_test(bad_class run RC 2 STDERR "--classes: unknown class 'perfect'"
    ARGS "--classes|ideal,perfect")
  pathmpc_mc_test(bad_property run RC 2 STDERR "--fail-on: unknown property 'crash'"
    ARGS "--fail-on|crash")
  pathmpc_mc_test(help run RC 0 ARGS "--help")

  # Seeds are full 64-bit, parsed strictly (digits only), and every seed of a
  # batch can be written for replay.
  pathmpc_mc_test(seed_leading_space run RC 2 STDERR "--seed: expected a seed in \\[0, 18446744073709551615\\] \\(digits only\\), got ' -1'"
    ARGS "--seed| -1")
  pathmpc_mc_test(seed_sign run RC 2 STDERR "--seed: expected a seed" ARGS "--seed|+5")
  pathmpc_mc_test(seed_overflow run RC 2 STDERR "--seed: expected a seed in .*got '18446744073709551616' \\(too large\\)"
    ARGS "--seed|18446744073709551616")
  pathmpc_mc_test(seed_far_overflow run RC 2 STDERR "--seed: expected a seed"
    ARGS "--seed|99999999999999999999999")
  pathmpc_mc_test(seed_last_overflow run RC 2 STDERR "--seed: the last seed, BASE \\+ scenes - 1, must be <= 18446744073709551615"
    ARGS "--seed|18446744073709551615|--scenes|2")
  pathmpc_mc_test(write_scenario_overflow run RC 2 STDERR "--write-scenario: expected a seed in .*too large"
    ARGS "--write-scenario|18446744073709551616")
  pathmpc_mc_test(write_scenario_space run RC 2 STDERR "--write-scenario: expected a seed"
    ARGS "--write-scenario| 7")
  pathmpc_mc_test(replay_seed_2_63 replay ARGS "--write-scenario|9223372036854775808|--classes|ideal")
  pathmpc_mc_test(replay_seed_max replay ARGS "--write-scenario|18446744073709551615|--classes|ideal")
  pathmpc_mc_test(run_seed_max run RC 0
    ARGS "--seed|18446744073709551615|--scenes|1|--classes|ideal|--quiet")
  pathmpc_mc_test(jobs_bound run RC 2 STDERR "--jobs: must be in \\[1, 256\\], got 257" ARGS "--jobs|257")
  pathmpc_mc_test(scenes_bound run RC 2 STDERR "--scenes: must be in \\[1, 20000\\], got 20001"
    ARGS "--scenes|20001")
  pathmpc_mc_test(horizon_bound run RC 2 STDERR "--horizon: must be in \\[1, 100\\], got 101"
    ARGS "--horizon|101")
  pathmpc_mc_test(integer_overflow run RC 2 STDERR "--max-delay: must be in" ARGS "--max-delay|4294967298")

  # A worker thread that cannot be started (here: the test hook, and a virtual
  # memory limit smaller than one thread's stack, which glibc sizes by ulimit -s) no longer ends
  # the program (it aborted, or exited 1 when no thread at all could start): the batch runs on the
  # threads that did start, here the calling one alone.
  pathmpc_mc_test(threads_unavailable_hook run RC 0
    ARGS "--scenes|4|--classes|ideal|--jobs|4|--quiet")
  set_tests_properties(pathmpc_montecarlo:threads_unavailable_hook PROPERTIES
    ENVIRONMENT PATHMPC_TEST_THREAD_LIMIT=1)
  if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize")  # the sanitizers' shadow memory needs more
    add_test(NAME pathmpc_montecarlo:threads_unavailable_ulimit
      COMMAND sh -c "ulimit -s 1000000 && ulimit -v 900000 && exec \"$0\" --scenes 12 --classes ideal --jobs 12 --quiet --out \"$1\""
              $<TARGET_FILE:pathmpc-montecarlo> ${_mc_work}/threads_unavailable_ulimit)
    set_tests_properties(pathmpc_montecarlo:threads_unavailable_ulimit PROPERTIES
      LABELS tool TIMEOUT 300)
  endif()
endif()
# ---- pathmpc-montecarlo (end)
