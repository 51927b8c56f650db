"""Defects found by adversarial testing, one test per defect: objects made
without their constructor, out-of-range enum values, settings without bounds, endless files,
64-bit seeds, thread creation failures, and reads of objects a run uses in another thread."""

import os
import pathlib
import subprocess
import threading

import numpy as np
import pytest

import pathmpc
from conftest import controller_and_plant

# Every class the extension binds (pybind11's metaclass), enums included.
CLASSES = sorted((name, obj) for name, obj in vars(pathmpc).items()
                 if isinstance(obj, type) and type(obj).__name__ == "pybind11_type")
ENUMS = [(name, cls) for name, cls in CLASSES if hasattr(cls, "__members__")]


def thesis_controller():
    path = pathmpc.ReferencePath(np.array([[-1.0, 0.0], [10.0, 0.0]]))
    return pathmpc.MpcController(pathmpc.VehicleParameters(), path)


# ---- item 7: no object is usable before its constructor ran ----------------------------------

def test_the_module_binds_the_classes_the_tests_expect():
    names = {name for name, _ in CLASSES}
    assert {"MpcController", "ReferencePath", "Plant", "ControllerSettings", "QpSolver",
            "Linearisation", "MismatchClass", "Scenario"} <= names


@pytest.mark.parametrize("name,cls", CLASSES)
def test_new_without_init_is_refused(name, cls):
    """Cls.__new__(Cls) used to give an object whose C++ part was never constructed:
    MpcController.__new__(MpcController).step(...) crashed, ReferencePath's length was garbage."""
    with pytest.raises(TypeError):
        cls.__new__(cls)
    with pytest.raises(TypeError):
        object.__new__(cls)


def test_the_reported_uninitialised_objects():
    with pytest.raises(TypeError):
        pathmpc.MpcController.__new__(pathmpc.MpcController).step((0.0, 0.0, 0.0), 0.5)
    with pytest.raises(TypeError):
        pathmpc.ReferencePath.__new__(pathmpc.ReferencePath).length
    # Construction itself, and subclasses, still work.
    assert thesis_controller().step((0.0, 0.1, 0.0), 0.5).status.usable

    class MySettings(pathmpc.ControllerSettings):
        pass
    assert MySettings(horizon=10).horizon == 10
    with pytest.raises(TypeError):
        MySettings.__new__(MySettings)


# ---- item 11: enum conversions refuse what is not an enumerator ------------------------------

@pytest.mark.parametrize("name,cls", ENUMS)
def test_enum_constructor_refuses_values_that_are_not_enumerators(name, cls):
    values = [int(v) for v in cls.__members__.values()]
    for v in cls.__members__.values():
        assert cls(int(v)) == v
    for bad in (max(values) + 1, min(values) - 1, 7, 9, 17, 2**40, -2**40):
        if bad in values:
            continue
        with pytest.raises(ValueError, match="is not a valid " + name):
            cls(bad)
    with pytest.raises(TypeError):
        cls(1.5)


def test_the_reported_out_of_range_enums():
    for cls, bad in ((pathmpc.Linearisation, 7), (pathmpc.Discretisation, 9),
                     (pathmpc.PassSide, 7), (pathmpc.MismatchClass, 17)):
        with pytest.raises(ValueError):
            cls(bad)
    # Fields and arguments take enumerators only: a plain int is refused too.
    s = pathmpc.ControllerSettings()
    with pytest.raises(TypeError):
        s.linearisation = 7
    with pytest.raises(TypeError):
        pathmpc.ControllerSettings(discretisation=9)
    with pytest.raises(TypeError):
        pathmpc.BatchSettings(classes=[17])
    controller = thesis_controller()
    controller.set_obstacles([pathmpc.Obstacle(x=2.0, y=0.03)])
    with pytest.raises(TypeError):
        controller.set_obstacle_side(0, 7)
    controller.set_obstacle_side(0, pathmpc.PassSide(1))
    assert controller.obstacle_side(0) == pathmpc.PassSide.left


# ---- item 8: every size-like and time-like setting has a bound -------------------------------

def test_size_and_time_settings_have_the_documented_bounds():
    lim = pathmpc.limits
    assert (lim.max_horizon, lim.max_body_points_per_side, lim.max_delay_steps, lim.max_obstacles,
            lim.max_boundary_samples, lim.max_controller_qp_iterations,
            lim.max_projection_iterations) == (100, 10, 100, 1000, 50, 1000, 100)
    assert lim.min_sample_time == 1e-3 and lim.max_run_steps == 1e6
    for field, good, bad in (("horizon", 100, 101), ("body_points_per_side", 10, 11),
                             ("delay_steps", 100, 10**9), ("max_obstacles", 1000, 1001),
                             ("sample_time", 1e-3, 1e-7)):
        assert getattr(pathmpc.ControllerSettings(**{field: good}), field) == good
        with pytest.raises(ValueError, match="ControllerSettings." + field):
            pathmpc.ControllerSettings(**{field: bad})
    with pytest.raises(ValueError,
                       match=r"CorridorSettings.boundary_samples: must be in \[1, 50\]"):
        pathmpc.CorridorSettings(boundary_samples=10**9)
    with pytest.raises(ValueError, match="ProjectionSettings.max_iterations"):
        pathmpc.ProjectionSettings(max_iterations=101)
    with pytest.raises(ValueError, match="PlantSettings.delay_steps"):
        pathmpc.PlantSettings(delay_steps=10**9)
    assert lim.max_plant_internal_steps == 1e5
    plant = pathmpc.Plant(pathmpc.PlantSettings(internal_step=1e-7))  # 5e5 steps per 0.05 s
    with pytest.raises(ValueError, match="PlantSettings.internal_step: must be >= dt / 100000"):
        plant.step(0.0, 0.5, 0.05)
    # The QP's budget is bounded in a controller (a QpSettings alone keeps its own).
    s = pathmpc.ControllerSettings()
    s.qp.max_iterations = 10**6
    path = pathmpc.ReferencePath(np.array([[-1.0, 0.0], [10.0, 0.0]]))
    with pytest.raises(ValueError, match="ControllerSettings.qp.max_iterations: must be <= 1000"):
        pathmpc.MpcController(pathmpc.VehicleParameters(), path, s)


def test_a_run_has_a_step_cap():
    controller = pathmpc.MpcController(pathmpc.VehicleParameters(),
                                       pathmpc.ReferencePath(np.array([[-1.0, 0.0], [10.0, 0.0]])),
                                       pathmpc.ControllerSettings(sample_time=1e-3))
    plant = pathmpc.Plant()
    with pytest.raises(ValueError, match="SimulationSettings.max_time: must be <= 1000000 sample"):
        pathmpc.run_closed_loop(controller, plant, controller.path,
                                pathmpc.SimulationSettings(max_time=1e4))


# ---- item 9: file reads are bounded ----------------------------------------------------------

@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_endless_files_stop_at_the_read_limit(tmp_path):
    with pytest.raises(pathmpc.ScenarioError, match="larger than 67108864 bytes"):
        pathmpc.load_scenario("/dev/zero")
    scenario = tmp_path / "s.json"
    scenario.write_text('{"path": {"csv": "/dev/zero"}}')
    with pytest.raises(pathmpc.ScenarioError, match="/dev/zero: larger than 67108864 bytes"):
        pathmpc.load_scenario(str(scenario))
    with pytest.raises(ValueError, match="/dev/zero: larger than 67108864 bytes"):
        pathmpc.ReferencePath.from_csv("/dev/zero")
    with pytest.raises(ValueError, match="larger than 67108864 bytes"):
        pathmpc.read_qps("/dev/zero")


# ---- item 10: every seed of a batch can be written for replay ---------------------------------

def test_batch_seeds_are_full_64_bit_and_replayable(tmp_path):
    with pytest.raises(ValueError, match="BatchSettings.base_seed: the last seed"):
        pathmpc.BatchSettings(base_seed=2**64 - 1, scenes_per_class=2)
    with pytest.raises(TypeError):
        pathmpc.BatchSettings(base_seed=2**64)
    batch = pathmpc.BatchSettings(classes=[pathmpc.MismatchClass.ideal], scenes_per_class=1,
                                  base_seed=2**64 - 1, jobs=1)
    (outcome,) = pathmpc.run_batch(batch)
    assert outcome.scene.seed == 2**64 - 1 and not outcome.error
    exe = os.environ.get("PATHMPC_MONTECARLO")
    if not exe:
        pytest.skip("PATHMPC_MONTECARLO is not set (run the tests through ctest)")
    for seed in (2**63, 2**64 - 1):
        out = subprocess.run([exe, "--write-scenario", str(seed), "--classes", "ideal", "--out",
                              str(tmp_path)], capture_output=True, text=True, check=True)
        written = pathlib.Path(out.stdout.strip()).read_text()
        scene = pathmpc.generate_scene(pathmpc.GeneratorSettings(), pathmpc.MismatchClass.ideal,
                                       seed)
        assert written == scene.scenario_json
        if seed == 2**64 - 1:
            assert written == outcome.scene.scenario_json


# ---- item 6: a thread that cannot be started does not end the process -------------------------

def test_run_batch_runs_on_the_threads_it_could_start(monkeypatch):
    with pytest.raises(ValueError, match="BatchSettings.jobs: must be in \\[1, 256\\]"):
        pathmpc.BatchSettings(jobs=257)
    with pytest.raises(ValueError, match="BatchSettings.scenes_per_class"):
        pathmpc.BatchSettings(scenes_per_class=20001)
    batch = pathmpc.BatchSettings(classes=[pathmpc.MismatchClass.ideal], scenes_per_class=3,
                                  jobs=1)
    serial = pathmpc.scenes_csv(pathmpc.run_batch(batch), timings=False)
    batch.jobs = 3
    monkeypatch.setenv("PATHMPC_TEST_THREAD_LIMIT", "1")  # the second extra thread fails
    assert pathmpc.scenes_csv(pathmpc.run_batch(batch), timings=False) == serial
    monkeypatch.setenv("PATHMPC_TEST_THREAD_LIMIT", "0")  # no extra thread at all
    assert pathmpc.scenes_csv(pathmpc.run_batch(batch), timings=False) == serial


# ---- item 12: an object in use by a run refuses every call -----------------------------------

def controller_calls(c):
    return {
        "step": lambda: c.step((0.0, 0.0, 0.0), 0.5),
        "set_obstacles": lambda: c.set_obstacles([]),
        "set_obstacle_side": lambda: c.set_obstacle_side(0, pathmpc.PassSide.left),
        "obstacle_side": lambda: c.obstacle_side(0),
        "set_path": lambda: c.set_path(pathmpc.ReferencePath(np.array([[0.0, 0.0], [5.0, 0.0]]))),
        "reset": lambda: c.reset(),
        "settings": lambda: c.settings,
        "vehicle": lambda: c.vehicle,
        "path": lambda: c.path,
        "result": lambda: c.result,
        "obstacle_intervals": lambda: c.obstacle_intervals,
        "last_qp": lambda: c.last_qp,
        "disturbance": lambda: c.disturbance,
        "set_disturbance": lambda: c.set_disturbance(pathmpc.Disturbance()),
        "reset_disturbance": lambda: c.reset_disturbance(),
    }


def plant_calls(p):
    return {
        "reset": lambda: p.reset((0.0, 0.0, 0.0)),
        "step": lambda: p.step(0.0, 0.5, 0.05),
        "drive": lambda: p.drive(0.0, 0.0, 0.05),
        "settings": lambda: p.settings,
        "true_pose": lambda: p.true_pose,
        "measured_pose": lambda: p.measured_pose,
        "substep_poses": lambda: p.substep_poses,
        "steering": lambda: p.steering,
        "road_wheel_angle": lambda: p.road_wheel_angle,
        "applied_command": lambda: p.applied_command,
        "speed": lambda: p.speed,
        "measured_speed": lambda: p.measured_speed,
        "acceleration": lambda: p.acceleration,
        "yaw_rate": lambda: p.yaw_rate,
        "lateral_velocity": lambda: p.lateral_velocity,
        "measured_yaw_rate": lambda: p.measured_yaw_rate,
        "measured_lateral_velocity": lambda: p.measured_lateral_velocity,
        "grip_usage": lambda: p.grip_usage,
        "time": lambda: p.time,
        "distance_travelled": lambda: p.distance_travelled,
        "copy": lambda: p.copy(),
    }


def public_names(cls):
    return {n for n in dir(cls) if not n.startswith("_")}


def test_every_controller_and_plant_call_is_covered_below():
    c, p = thesis_controller(), pathmpc.Plant()
    assert public_names(pathmpc.MpcController) == set(controller_calls(c))
    assert public_names(pathmpc.Plant) == set(plant_calls(p))


def test_an_object_in_use_by_a_run_refuses_every_call(scenarios):
    """A run in another thread has released the GIL and uses the controller and the plant: every
    method and property raises RuntimeError (obstacle_intervals, obstacle_side, plant.copy() and
    path used to read them while the run wrote them)."""
    sc = pathmpc.load_scenario(str(scenarios / "thesis_obstacles.json"))
    controller, plant = controller_and_plant(sc)
    path = controller.path
    started, checked = threading.Event(), threading.Event()
    errors = []

    def progress(row):  # holds the run in its first row until the checks are done
        started.set()
        checked.wait(60)

    def run():
        try:
            pathmpc.run_closed_loop(controller, plant, path, sc.simulation_settings,
                                    progress=progress)
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(e)
    thread = threading.Thread(target=run)
    thread.start()
    try:
        assert started.wait(60)
        for what, calls in (("MpcController", controller_calls(controller)),
                            ("Plant", plant_calls(plant))):
            for name, call in calls.items():
                with pytest.raises(RuntimeError, match=what + " is in use by a run"):
                    call()
        with pytest.raises(RuntimeError, match="in use"):
            pathmpc.run_closed_loop(controller, plant, path, sc.simulation_settings)
    finally:
        checked.set()
        thread.join()
    assert not errors
    # Afterwards every call works again.
    assert controller.obstacle_side(0) in tuple(pathmpc.PassSide.__members__.values())
    assert plant.copy().time == plant.time
