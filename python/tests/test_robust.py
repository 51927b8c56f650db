"""Defects found by adversarial testing (issue 27, items 6-12), one test per defect."""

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
            lim.max_projection_iterations) == (100, 10, 100, 1000, 100, 1000, 100)
    assert lim.min_sample_time == 1e-3 and lim.max_run_steps == 1e6
    for field, good, bad in (("horizon", 100, 101), ("body_points_per_side", 10, 11),
                             ("delay_steps", 100, 10**9), ("max_obstacles", 1000, 1001),
                             ("sample_time", 1e-3, 1e-7)):
        assert getattr(pathmpc.ControllerSettings(**{field: good}), field) == good
        with pytest.raises(ValueError, match="ControllerSettings." + field):
            pathmpc.ControllerSettings(**{field: bad})
    with pytest.raises(ValueError, match="CorridorSettings.boundary_samples: must be <= 100"):
        pathmpc.CorridorSettings(boundary_samples=10**9)
    with pytest.raises(ValueError, match="ProjectionSettings.max_iterations"):
        pathmpc.ProjectionSettings(max_iterations=101)
    with pytest.raises(ValueError, match="PlantSettings.delay_steps"):
        pathmpc.PlantSettings(delay_steps=10**9)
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
