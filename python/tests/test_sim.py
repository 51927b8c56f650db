"""The simulator and the Monte Carlo tool from Python: the plant against closed forms,
run_closed_loop against the scenario runner, parallel runs in threads (the GIL is released)
against serial ones, and the generator's determinism."""

import concurrent.futures
import math
import threading
import time

import numpy as np
import pytest

import pathmpc
from conftest import controller_and_plant

NON_TIMING = ["t", "s", "x", "y", "yaw", "e_y", "e_psi", "e_y_measured", "steering_command",
              "steering_actual", "status", "qp_iterations", "max_slack", "speed",
              "accel_command", "accel_actual", "motion"]


def assert_same_log(a, b):
    for c in NON_TIMING:
        np.testing.assert_array_equal(a[c], b[c], err_msg=c)


def test_plant_drives_a_circle():
    vehicle = pathmpc.VehicleParameters()
    plant = pathmpc.Plant(pathmpc.PlantSettings(vehicle=vehicle))
    delta = 0.2
    plant.reset(pathmpc.Pose2(0.0, 0.0, 0.0), steering=delta)
    v, dt = 0.5, 0.05
    for _ in range(100):
        plant.step(delta, v, dt)
    # Constant steering: a circle of radius l / tan(delta) through the origin, centre (0, R).
    radius = vehicle.wheelbase / math.tan(delta)
    p = plant.true_pose
    assert math.hypot(p.x, p.y - radius) == pytest.approx(radius, rel=1e-9)
    assert plant.distance_travelled == pytest.approx(v * 100 * dt, rel=1e-12)
    assert plant.time == pytest.approx(5.0)
    # The last step's internal steps (dt / 10 each): the last is the pose now.
    sub = plant.substep_poses
    assert len(sub) == 10 and tuple(sub[-1]) == tuple(p)
    # drive(): from rest at max_accel for 1 s without lag: v = a t, distance a t^2 / 2.
    plant.reset(pathmpc.Pose2(0.0, 0.0, 0.0))
    for _ in range(20):
        plant.drive(0.0, vehicle.max_accel, dt)
    assert plant.speed == pytest.approx(vehicle.max_accel * 1.0, rel=1e-9)
    assert plant.true_pose.x == pytest.approx(0.5 * vehicle.max_accel, rel=1e-6)
    with pytest.raises(ValueError, match="finite"):
        plant.step(float("nan"), v, dt)


def test_single_track_plant_from_settings_and_scenario_key():
    """PlantSettings.model / tyre select the single-track plant; its yaw rate in a steady turn
    is the linear bicycle's v delta / (l + K v^2), K = (m / l) (l_r / C_f - l_f / C_r)."""
    settings = pathmpc.PlantSettings(model=pathmpc.PlantModel.single_track,
                                     tyre=pathmpc.TyreModel.linear)
    assert settings.model == pathmpc.PlantModel.single_track
    with pytest.raises(ValueError):
        pathmpc.PlantModel(5)
    plant = pathmpc.Plant(settings)
    vehicle = settings.vehicle
    delta, v = 0.05, 3.0
    plant.reset(pathmpc.Pose2(0.0, 0.0, 0.0), steering=delta, speed=v)
    for _ in range(300):
        plant.step(delta, v, 0.01)
    lf, lr, l = vehicle.wheelbase - vehicle.cg_to_rear_axle, vehicle.cg_to_rear_axle, vehicle.wheelbase
    k = vehicle.mass / l * (lr / vehicle.cornering_stiffness_front -
                            lf / vehicle.cornering_stiffness_rear)
    assert plant.yaw_rate == pytest.approx(v * delta / (l + k * v * v), rel=5e-3)
    assert plant.measured_yaw_rate == plant.yaw_rate
    assert plant.lateral_velocity < 0  # the rear axle slips outwards in a left turn
    assert plant.measured_lateral_velocity == plant.lateral_velocity
    assert 0 < plant.grip_usage < 1
    # the kinematic plant: no slip
    kinematic = pathmpc.Plant(pathmpc.PlantSettings())
    kinematic.reset(pathmpc.Pose2(0.0, 0.0, 0.0), steering=delta, speed=v)
    kinematic.step(delta, v, 0.01)
    assert kinematic.lateral_velocity == 0
    assert kinematic.yaw_rate == pytest.approx(v * math.tan(delta) / l, rel=1e-12)


def closed_loop_of(scenario):
    """scenario's controller and plant, run with run_closed_loop as tools::run_scenario does."""
    controller, plant = controller_and_plant(scenario)
    return pathmpc.run_closed_loop(controller, plant, controller.path,
                                   scenario.simulation_settings)


def test_run_closed_loop_equals_the_scenario_runner(scenarios):
    sc = pathmpc.load_scenario(str(scenarios / "thesis_obstacles.json"))
    mine = closed_loop_of(sc)
    theirs = pathmpc.run_scenario(sc)
    assert mine["completed"] and mine["termination"] == theirs["termination"]
    assert_same_log(mine["log"], theirs["log"])
    timing = {k for k in mine["metrics"] if k.startswith(("solve_time", "step_time"))}
    assert {k: v for k, v in mine["metrics"].items() if k not in timing} == \
        {k: v for k, v in theirs["metrics"].items() if k not in timing}
    assert mine["metrics"]["collisions"] == 0


def test_progress_callback_sees_every_row(scenarios):
    sc = pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"))
    controller, plant = controller_and_plant(sc)
    rows = []
    out = pathmpc.run_closed_loop(controller, plant, sc.reference_path,
                                  pathmpc.SimulationSettings(distance=2.0, speed=0.5),
                                  progress=rows.append)
    assert len(rows) == len(out["log"]["t"]) > 0
    assert [r["e_y"] for r in rows] == list(out["log"]["e_y"])

    def fail(row):
        raise RuntimeError("stop here")
    with pytest.raises(RuntimeError, match="stop here"):
        pathmpc.run_closed_loop(controller, plant, sc.reference_path,
                                pathmpc.SimulationSettings(distance=2.0, speed=0.5), progress=fail)


def test_threads_run_scenarios_in_parallel_with_the_same_results(scenarios):
    files = [str(scenarios / n) for n in ("thesis_track_0.4.json", "thesis_track_-0.4.json",
                                          "thesis_obstacles.json", "thesis_fig9_obstacles.json")]
    serial = [pathmpc.run_scenario(f) for f in files]
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(pathmpc.run_scenario, files))
    for a, b in zip(serial, parallel):
        assert_same_log(a["log"], b["log"])
        assert a["exit_code"] == b["exit_code"] == 0


def test_a_run_releases_the_gil(scenarios):
    """A Python thread samples the clock while the main thread runs part of a Monza lap (no
    Python callback, so no Python code runs in the main thread during the run). Had the run kept
    the GIL, the sampling thread could not run during it at all; it does, in its second half."""
    samples, stop = [], threading.Event()

    def sampler():
        while not stop.is_set():
            samples.append(time.perf_counter())
            time.sleep(0)
    thread = threading.Thread(target=sampler)
    thread.start()
    try:
        start = time.perf_counter()
        result = pathmpc.run_scenario(str(scenarios / "race_monza.json"),
                                      ["simulation.distance_m=60"])
        end = time.perf_counter()
    finally:
        stop.set()
        thread.join()
    assert len(result["log"]["t"]) > 500
    middle = 0.5 * (start + end)
    assert sum(middle < t < end for t in samples) > 10


def test_batch_progress_errors_are_raised_after_the_batch():
    batch = pathmpc.BatchSettings(classes=[pathmpc.MismatchClass.ideal], scenes_per_class=3,
                                  jobs=2)
    calls = []

    def fail(done, total):
        calls.append(done)
        raise ZeroDivisionError("from the callback")
    with pytest.raises(ZeroDivisionError, match="from the callback"):
        pathmpc.run_batch(batch, progress=fail)
    assert len(calls) == 1  # not called again after the first error


def test_montecarlo_generator_and_runner():
    g = pathmpc.GeneratorSettings(max_obstacles=3)
    a = pathmpc.generate_scene(g, pathmpc.MismatchClass.lag, 11)
    b = pathmpc.generate_scene(g, pathmpc.MismatchClass.lag, 11)
    c = pathmpc.generate_scene(g, pathmpc.MismatchClass.ideal, 11)
    assert a.scenario_json == b.scenario_json and a.seed == 11
    assert (a.speed_m_s, a.obstacles) == (c.speed_m_s, c.obstacles)  # same geometry per seed
    assert a.lag_declared and a.steer_time_constant_s > 0
    batch = pathmpc.BatchSettings(generator=g, classes=[pathmpc.MismatchClass.ideal],
                                  scenes_per_class=4, base_seed=5, jobs=2)
    done = []
    outcomes = pathmpc.run_batch(batch, progress=lambda d, t: done.append((d, t)))
    assert [o.scene.seed for o in outcomes] == [5, 6, 7, 8]
    assert sorted(done) == [(1, 4), (2, 4), (3, 4), (4, 4)]
    for o in outcomes:
        single = pathmpc.run_scene(pathmpc.generate_scene(g, pathmpc.MismatchClass.ideal,
                                                          o.scene.seed))
        assert (single.steps, single.body_clearance_m, single.completed) == \
            (o.steps, o.body_clearance_m, o.completed)
        assert o.error == "" and o.body_collisions == 0
    summary = pathmpc.montecarlo_summary(outcomes)
    assert "classes" in summary or "overall" in summary
    assert pathmpc.scenes_csv(outcomes, timings=False).count("\n") == 5
    with pytest.raises(ValueError, match=r"GeneratorSettings\.horizon"):
        g.horizon = 0



def test_montecarlo_dynamic_classes_and_vehicle_size():
    full = pathmpc.GeneratorSettings(vehicle=pathmpc.VehicleSize.full,
                                     tyre=pathmpc.TyreModel.magic_formula)
    dyn = pathmpc.generate_scene(full, pathmpc.MismatchClass.dynamic, 3)
    kin = pathmpc.generate_scene(full, pathmpc.MismatchClass.dynamic_kinematic, 3)
    # The two models see the same scene: only the controller's model differs.
    assert (dyn.speed_m_s, dyn.obstacles, dyn.distance_m) == \
        (kin.speed_m_s, kin.obstacles, kin.distance_m)
    assert dyn.vehicle == pathmpc.VehicleSize.full and dyn.tyre == pathmpc.TyreModel.magic_formula
    assert 8.0 <= dyn.speed_m_s <= 25.0
    a = pathmpc.parse_scenario(dyn.scenario_json)
    b = pathmpc.parse_scenario(kin.scenario_json)
    assert a.controller.model == pathmpc.ModelKind.dynamic
    assert b.controller.model == pathmpc.ModelKind.kinematic
    for sc in (a, b):
        assert sc.controller.discretisation == pathmpc.Discretisation.exact
        assert sc.controller.longitudinal.enabled
        assert sc.controller.longitudinal.cruise_speed == pytest.approx(dyn.speed_m_s)
        assert sc.plant.model == pathmpc.PlantModel.single_track
        assert sc.plant.tyre == pathmpc.TyreModel.magic_formula
        assert sc.plant.vehicle == sc.vehicle  # no mismatch but the model's form
    # CommonRoad's BMW 320i (parameters_vehicle2): the cornering stiffnesses from its normalised
    # C_S = 20.898 1/rad, mu = 1.0489 and the static axle loads, computed here independently.
    v = a.vehicle
    lf, lr, m, g = 1.1562, 1.4227, 1093.3, 9.81
    assert v.wheelbase == pytest.approx(lf + lr, abs=1e-4)
    assert v.cg_to_rear_axle == pytest.approx(lr) and v.mass == pytest.approx(m)
    assert v.cornering_stiffness_front == pytest.approx(1.0489 * 20.898 * m * g * lr / (lf + lr),
                                                        rel=1e-3)
    assert v.cornering_stiffness_rear == pytest.approx(1.0489 * 20.898 * m * g * lf / (lf + lr),
                                                       rel=1e-3)
    assert pathmpc.dynamic_vehicle(pathmpc.VehicleSize.full) == v
    # The vehicle size changes the dynamic classes only: the other classes stay the 1:10 scenes.
    for c in (pathmpc.MismatchClass.ideal, pathmpc.MismatchClass.surprise):
        assert pathmpc.generate_scene(full, c, 3).scenario_json == \
            pathmpc.generate_scene(pathmpc.GeneratorSettings(), c, 3).scenario_json
    # A small scene runs, and reports its tracking and grip.
    small = pathmpc.generate_scene(pathmpc.GeneratorSettings(), pathmpc.MismatchClass.dynamic, 4)
    assert 2.0 <= small.speed_m_s <= 5.0 and small.vehicle == pathmpc.VehicleSize.small
    o = pathmpc.run_scene(small)
    assert o.error == "" and o.completed and o.body_collisions == 0
    assert not o.body_road_departure and not o.nan
    assert 0 < o.peak_grip_usage < 1 and 0 < o.max_abs_e_y_m < 0.5
    assert o.time_s > small.distance_m / 5.0  # never faster than the top of the speed range
    summary = pathmpc.montecarlo_summary([o])
    assert summary["classes"]["dynamic"]["dynamic"]["small"]["scenes"] == 1
    with pytest.raises(ValueError, match=r"VehicleSize"):
        pathmpc.VehicleSize(5)

def test_metrics_measure_the_body_between_the_samples():
    """At 5 m/s and 0.1 s (0.5 m per sample, more than the 0.45 m body) a 0.02 m wall
    across the whole road, 0.015 m ahead of the first row's body, is behind the second row's:
    the body runs through it between the two samples (the controller cannot avoid it so close),
    a collision, with the closest approach in the trace between the rows."""
    path = pathmpc.ReferencePath(np.array([[-1.0, 0.0], [20.0, 0.0]]),
                                 width_right=np.full(2, 0.6), width_left=np.full(2, 0.6))
    settings = pathmpc.ControllerSettings(sample_time=0.1)
    controller = pathmpc.MpcController(pathmpc.VehicleParameters(), path, settings)
    controller.set_obstacles([pathmpc.Obstacle(x=0.41, y=0.0, length=0.02, width=1.2)])
    plant = pathmpc.Plant()
    plant.reset(pathmpc.Pose2(0.0, 0.0, 0.0))
    controller.reset(plant.steering)
    run = pathmpc.run_closed_loop(controller, plant, path,
                                  pathmpc.SimulationSettings(speed=5.0, distance=3.0))
    log, trace, m = run["log"], run["trace"], run["metrics"]
    assert len(trace["x"]) == 10 * len(log["x"])  # the plant's internal steps
    assert np.all(trace["row"] == np.repeat(np.arange(len(log["x"])), 10))
    # No row's body reaches the wall (x in [0.40, 0.42]): the body spans [x - 0.065, x + 0.385]
    # (the heading stays 0).
    assert np.max(np.abs(log["yaw"])) < 1e-9
    assert not np.any((log["x"] + 0.385 >= 0.40) & (log["x"] - 0.065 <= 0.42))
    assert m["collisions"] == 1 and m["outcome"] == "collision"
    o = m["obstacles"][0]
    assert o["clearance_m"] == pytest.approx(-0.235, abs=1e-4)  # the wall at the body's middle
    assert o["closest_row"] == 0
    assert o["closest_t"] == pytest.approx((0.41 - 0.16) / 5.0, abs=1e-4)
    assert o["closest_pose"][0] == pytest.approx(0.41 - 0.16, abs=2e-4)


# The keys of sim::Metrics and sim::ObstacleMetrics in declaration order
# (include/pathmpc/sim/metrics.hpp), written out here: the metrics dict and summary.json's metrics
# carry exactly these, in this order (tests/test_metrics_fields.cpp checks Metrics::write_json
# and summary.json against the same list).
METRICS_KEYS = [
    "steps", "completed", "termination", "distance_m", "settling_distance_m", "overshoot_m",
    "max_abs_e_y_m", "obstacles", "collisions", "reference_point_collisions", "min_clearance_m",
    "max_clearance_m", "reference_point_min_clearance_m", "reference_point_max_clearance_m",
    "road_departure", "min_road_margin_m", "reference_point_road_departure",
    "reference_point_min_road_margin_m", "solve_time_median_us", "solve_time_p99_us",
    "solve_time_max_us", "step_time_median_us", "step_time_p99_us", "step_time_max_us",
    "qp_iterations_median", "qp_iterations_max", "status_counts", "max_slack", "outcome",
    "time_s", "peak_lat_accel_m_s2", "peak_lat_jerk_m_s3", "min_speed_m_s", "max_speed_m_s",
    "stop_clearance_m", "peak_grip_usage",
]
OBSTACLE_KEYS = ["clearance_m", "reference_point_clearance_m", "side", "closest_row",
                 "closest_s", "closest_t", "closest_pose"]
# summary.json: the scenario's name, the metrics, then the tool's own keys.
SUMMARY_KEYS = ["name"] + METRICS_KEYS + ["wall_time_s", "derived_settings", "plot"]


def summary_tolerance(key):
    """How far summary.json's number may lie from the full-precision one: half of its rounding
    (docs/scenario-format.md: computation times to 2 decimals, max_slack to 9, else 6)."""
    if key.endswith("_us"):
        return 0.5e-2 + 1e-9
    if key == "max_slack":
        return 0.5e-9 + 1e-15
    return 0.5e-6 + 1e-12


def assert_summary_value(key, full, rounded):
    if full is None or isinstance(full, (bool, int, str, dict)):
        assert rounded == full, key
    elif isinstance(full, tuple):  # closest_pose: (x, y, yaw) in Python, [x, y, yaw] in JSON
        assert len(rounded) == len(full) == 3
        for a, b in zip(full, rounded):
            assert b == pytest.approx(a, abs=summary_tolerance(key)), key
    elif math.isfinite(full):
        assert rounded == pytest.approx(full, abs=summary_tolerance(key)), key
    else:
        assert rounded is None, key  # non-finite numbers have no JSON form


def test_metrics_dict_and_summary_have_the_same_keys_and_values(scenarios):
    sc = pathmpc.load_scenario(str(scenarios / "thesis_obstacles.json"))
    run = pathmpc.run_scenario(sc)
    m, summary, log = run["metrics"], run["summary"], run["log"]
    assert list(m) == METRICS_KEYS
    assert list(summary) == SUMMARY_KEYS
    assert len(m["obstacles"]) == len(summary["obstacles"]) == len(sc.obstacles) == 3
    for o, s in zip(m["obstacles"], summary["obstacles"]):
        assert list(o) == list(s) == OBSTACLE_KEYS
        for key in OBSTACLE_KEYS:
            assert_summary_value(key, o[key], s[key])
    for key in METRICS_KEYS:
        if key != "obstacles":
            assert_summary_value(key, m[key], summary[key])

    # The values against the log, computed here (definitions: sim/metrics.hpp).
    n = len(log["t"])
    assert m["steps"] == n > 300
    assert (m["completed"], m["termination"], m["time_s"]) == \
        (run["completed"], run["termination"], run["end_time"])
    assert m["outcome"] == "completed" and m["stop_clearance_m"] is None
    assert m["distance_m"] == log["s"][-1] - log["s"][0]
    assert m["max_abs_e_y_m"] == np.max(np.abs(log["e_y"]))
    assert m["max_slack"] == np.max(log["max_slack"])
    statuses, counts = np.unique(log["status"], return_counts=True)
    assert m["status_counts"] == dict(zip(statuses.tolist(), counts.tolist()))
    for column in ("solve_time", "step_time"):
        values = log[f"{column}_us"]
        assert m[f"{column}_median_us"] == pytest.approx(np.median(values), rel=1e-12)
        assert m[f"{column}_p99_us"] == pytest.approx(np.percentile(values, 99), rel=1e-12)
        assert m[f"{column}_max_us"] == np.max(values)
    assert m["qp_iterations_median"] == np.median(log["qp_iterations"])
    assert m["qp_iterations_max"] == np.max(log["qp_iterations"])
    assert (m["min_speed_m_s"], m["max_speed_m_s"]) == (np.min(log["speed"]), np.max(log["speed"]))
    # The lateral acceleration v^2 tan(delta) / l with the wheel angle at the end of each sample
    # and the speed there (the next row's), and its change per sample.
    v_end = np.append(log["speed"][1:], log["speed"][-1])
    lat = v_end ** 2 * np.tan(log["steering_actual"]) / sc.plant.vehicle.wheelbase
    assert m["peak_lat_accel_m_s2"] == pytest.approx(np.max(np.abs(lat)), rel=1e-12)
    jerk = np.abs(np.diff(lat)) / np.diff(log["t"])
    assert m["peak_lat_jerk_m_s3"] == pytest.approx(np.max(jerk), rel=1e-9)
    # The per-obstacle figures and their extremes.
    clearances = [o["clearance_m"] for o in m["obstacles"]]
    reference = [o["reference_point_clearance_m"] for o in m["obstacles"]]
    assert m["collisions"] == sum(c < 0 for c in clearances) == 0
    assert m["reference_point_collisions"] == sum(c < 0 for c in reference) == 0
    assert (m["min_clearance_m"], m["max_clearance_m"]) == (min(clearances), max(clearances))
    assert (m["reference_point_min_clearance_m"], m["reference_point_max_clearance_m"]) == \
        (min(reference), max(reference))
    for o in m["obstacles"]:
        k = o["closest_row"]
        assert 0 <= k < n - 1 and log["t"][k] <= o["closest_t"] <= log["t"][k + 1]
        assert log["s"][k] <= o["closest_s"] <= log["s"][k + 1]
        assert o["side"] in ("left", "right")
    assert [o["side"] for o in m["obstacles"]] == ["right", "left", "left"]


def test_plant_steering_offset_and_its_scenario_key(scenarios):
    """PlantSettings.steer_offset b: the road wheels stand at the actuator's angle + b, so a zero
    command drives the circle of radius l / tan(b) while steering reads 0; the scenario key is
    plant.steer_offset_deg (degrees in the file, radians here)."""
    b = 0.03
    plant = pathmpc.Plant(pathmpc.PlantSettings(steer_offset=b))
    plant.reset(pathmpc.Pose2(0.0, 0.0, 0.0))
    for _ in range(100):
        plant.step(0.0, 0.5, 0.05)
    radius = plant.settings.vehicle.wheelbase / math.tan(b)
    p = plant.true_pose
    assert math.hypot(p.x, p.y - radius) == pytest.approx(radius, rel=1e-9)
    assert plant.steering == 0 and plant.road_wheel_angle == pytest.approx(b, rel=1e-15)
    with pytest.raises(ValueError, match="steer_offset"):
        pathmpc.PlantSettings(steer_offset=0.25)
    sc = pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"),
                               ["plant.steer_offset_deg=-2"])
    assert sc.plant.steer_offset == pytest.approx(math.radians(-2), rel=1e-15)
    with pytest.raises(pathmpc.ScenarioError) as error:
        pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"),
                              ["plant.steer_offset_deg=12"])
    assert error.value.key == "plant.steer_offset_deg"


def test_montecarlo_disturbance_classes_and_the_estimator_option():
    g = pathmpc.GeneratorSettings()
    signs = set()
    for seed in range(1, 21):
        bias = pathmpc.generate_scene(g, pathmpc.MismatchClass.bias, seed)
        ideal = pathmpc.generate_scene(g, pathmpc.MismatchClass.ideal, seed)
        assert 0.5 <= abs(bias.steer_offset_deg) <= 3.0
        signs.add(bias.steer_offset_deg > 0)
        assert (bias.speed_m_s, bias.obstacles, bias.distance_m) == \
            (ideal.speed_m_s, ideal.obstacles, ideal.distance_m)  # the ideal class's scene
        sc = pathmpc.parse_scenario(bias.scenario_json)
        assert sc.plant.steer_offset == pytest.approx(math.radians(bias.steer_offset_deg),
                                                      rel=1e-12)
        assert pathmpc.parse_scenario(ideal.scenario_json).plant.steer_offset == 0
    assert signs == {True, False}
    # The two halves of the delay class: its plant delay of the seed, declared or not; where the
    # delay class drew a half, its scene is that class's scene (up to the name).
    halves = {True: 0, False: 0}
    for seed in range(1, 31):
        mixed = pathmpc.generate_scene(g, pathmpc.MismatchClass.delay, seed)
        declared = pathmpc.generate_scene(g, pathmpc.MismatchClass.delay_declared, seed)
        undeclared = pathmpc.generate_scene(g, pathmpc.MismatchClass.delay_undeclared, seed)
        assert mixed.plant_delay_steps == declared.plant_delay_steps == \
            undeclared.plant_delay_steps
        assert declared.controller_delay_steps == declared.plant_delay_steps
        assert undeclared.controller_delay_steps == 0
        if mixed.plant_delay_steps == 0:
            continue
        is_declared = mixed.controller_delay_steps == mixed.plant_delay_steps
        halves[is_declared] += 1
        same = declared if is_declared else undeclared
        name = "delay_declared" if is_declared else "delay_undeclared"
        assert same.scenario_json.replace(f"mc-{name}-", "mc-delay-") == mixed.scenario_json
    assert halves[True] > 0 and halves[False] > 0
    # --estimator on: every class's controller gets the disturbance estimator, nothing else
    # changes, and scenes.csv records it.
    on = pathmpc.GeneratorSettings(estimator=True)
    for cls in (pathmpc.MismatchClass.ideal, pathmpc.MismatchClass.surprise,
                pathmpc.MismatchClass.dynamic):
        a = pathmpc.generate_scene(on, cls, 4)
        b = pathmpc.generate_scene(g, cls, 4)
        assert a.estimator and not b.estimator
        assert pathmpc.parse_scenario(a.scenario_json).controller.disturbance.enabled
        assert not pathmpc.parse_scenario(b.scenario_json).controller.disturbance.enabled
        assert a.scenario_json.replace('"disturbance": {\n      "enabled": true',
                                       '"disturbance": {\n      "enabled": false') == \
            b.scenario_json
    batch = pathmpc.BatchSettings(generator=on, classes=[pathmpc.MismatchClass.bias],
                                  scenes_per_class=1, jobs=1)
    (outcome,) = pathmpc.run_batch(batch)
    csv = pathmpc.scenes_csv([outcome], timings=False).splitlines()
    assert csv[0].endswith(",end_e_y_m,steer_offset_deg,estimator")
    assert csv[1].endswith(f",{outcome.scene.steer_offset_deg:.6f},on")
    assert pathmpc.montecarlo_summary([outcome])["classes"]["bias"]["estimator"] == "on"
    with pytest.raises(ValueError, match=r"GeneratorSettings\.steer_offset_deg"):
        on.steer_offset_deg = (0.5, 20.0)
