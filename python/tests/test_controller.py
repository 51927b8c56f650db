"""MpcController.step() from Python equals the C++ controller on the same inputs (bit for bit,
against the separate C++ program step_reference.cpp), and the objects own what they refer to."""

import gc
import math
import subprocess
import weakref

import numpy as np
import pytest

import pathmpc
from conftest import controller_and_plant

WAYPOINTS = np.array([[-1.0, 0.0], [5.0, 0.0], [12.0, 1.5]])


def reference_controller(longitudinal):
    """The controller of step_reference.cpp, built through the bindings."""
    settings = pathmpc.ControllerSettings()
    settings.longitudinal.enabled = longitudinal
    vehicle = pathmpc.VehicleParameters(steer_time_constant=0.05)
    controller = pathmpc.MpcController(vehicle, pathmpc.ReferencePath(WAYPOINTS), settings)
    controller.set_obstacles([pathmpc.Obstacle(x=3.0, y=0.02, length=0.14, width=0.14),
                              pathmpc.Obstacle(x=6.0, y=-0.05, length=0.2, width=0.1, yaw=0.3)])
    return controller


def poses(longitudinal):
    """A drive along the path with a lateral wobble, a NaN and a pose far off the path (both
    must give a status, not an exception), with and without a measured wheel angle."""
    rng = np.random.default_rng(7)
    out = []
    for k in range(120):
        x = -0.5 + 0.05 * k
        y = 0.1 * math.sin(0.3 * k) + rng.normal(0, 0.01)
        yaw = 0.05 * math.cos(0.3 * k)
        speed = (0.02 * k if longitudinal else 0.5)
        wheel = None if k % 3 else float(rng.normal(0, 0.05))
        out.append((x, y, yaw, speed, wheel))
    out[40] = (float("nan"), 0.0, 0.0, 0.5, None)
    out[41] = (3.0, 5.0, 0.0, 0.5, None)
    return out


@pytest.mark.parametrize("longitudinal", [False, True])
def test_step_equals_cpp(longitudinal, step_reference_exe):
    inputs = poses(longitudinal)
    text = "\n".join(" ".join(repr(v) for v in p if v is not None) for p in inputs) + "\n"
    args = [str(step_reference_exe)] + (["longitudinal"] if longitudinal else [])
    done = subprocess.run(args, input=text, capture_output=True, text=True, check=True)
    expected = [line.split() for line in done.stdout.splitlines()]
    assert len(expected) == len(inputs)

    controller = reference_controller(longitudinal)
    statuses = set()
    for (x, y, yaw, speed, wheel), want in zip(inputs, expected):
        r = controller.step((x, y, yaw), speed, wheel)
        statuses.add(r.status)
        assert int(r.status.value) == int(want[0])
        assert int(r.motion.value) == int(want[1])
        assert r.qp_iterations == int(want[2])
        assert r.steering == float(want[3])
        assert r.acceleration == float(want[4])
        got = np.concatenate([
            np.column_stack([r.predicted_frenet.T, r.predicted_speed]).ravel(),
            [r.frenet.s, r.frenet.e_y, r.frenet.e_psi, r.ds],
            np.column_stack([r.predicted_world.T, r.corridor_lower, r.corridor_upper,
                             r.predicted_wheel_angle, r.stage_violation]).ravel(),
            r.body_bound.ravel(order="F")])
        np.testing.assert_array_equal(got, np.array(want[5:], dtype=float))
    assert pathmpc.ControllerStatus.invalid_input in statuses
    assert pathmpc.ControllerStatus.projection_failed in statuses
    assert pathmpc.ControllerStatus.optimal in statuses


def test_results_are_independent_snapshots():
    controller = reference_controller(False)
    first = controller.step(pathmpc.Pose2(0.0, 0.1, 0.0), 0.5)
    kept = first.predicted_frenet.copy()
    second = controller.step(pathmpc.Pose2(0.1, 0.05, 0.0), 0.5)
    np.testing.assert_array_equal(first.predicted_frenet, kept)
    assert not np.array_equal(second.predicted_frenet, kept)
    assert not first.predicted_frenet.flags.writeable
    assert first.predicted_frenet.shape == (3, controller.settings.horizon)
    assert controller.result.steering == second.steering


def test_controller_outlives_its_path_and_projector_keeps_path_alive():
    path = pathmpc.ReferencePath(WAYPOINTS)
    length = path.length
    controller = pathmpc.MpcController(pathmpc.VehicleParameters(), path)
    projector = pathmpc.FrenetProjector(path)
    ref = weakref.ref(path)
    del path
    gc.collect()
    assert ref() is not None  # the projector keeps it
    del projector
    gc.collect()
    assert ref() is None  # the controller has its own copy
    assert controller.path.length == length
    assert controller.step((0.0, 0.0, 0.0), 0.5).status.usable
    # A view into the controller's path stays valid while it is held.
    own = controller.path
    del controller
    gc.collect()
    assert own.length == length


def test_getters_are_copies_that_cannot_change_the_controller():
    controller = reference_controller(False)
    horizon = controller.settings.horizon
    settings = controller.settings
    settings.horizon = 50  # changes the copy only: the controller is sized for its horizon
    controller.vehicle.wheelbase = 5.0
    controller.path.set_speed_limits(np.array([1.0, 1.0, 1.0]))
    assert controller.settings.horizon == horizon
    assert controller.vehicle.wheelbase == pathmpc.VehicleParameters().wheelbase
    assert not controller.path.has_speed_limits
    assert controller.step((0.0, 0.1, 0.0), 0.5).predicted_s.shape == (horizon,)


def test_a_controller_in_a_run_refuses_other_calls(scenarios):
    sc = pathmpc.load_scenario(str(scenarios / "thesis_track_0.4.json"))
    controller, plant = controller_and_plant(sc)
    seen = []

    def meddle(row):
        for call in (lambda: controller.step((0.0, 0.0, 0.0), 0.5), lambda: controller.reset(),
                     lambda: controller.set_obstacles([]), lambda: plant.step(0.0, 0.5, 0.05),
                     lambda: pathmpc.run_closed_loop(controller, plant, sc.reference_path)):
            with pytest.raises(RuntimeError, match="in use by a run"):
                call()
        seen.append(row["t"])
    out = pathmpc.run_closed_loop(controller, plant, sc.reference_path,
                                  pathmpc.SimulationSettings(distance=1.0, speed=0.5),
                                  progress=meddle)
    assert len(seen) == len(out["log"]["t"]) > 0 and out["completed"]
    assert controller.step((0.0, 0.0, 0.0), 0.5).status.usable  # free again afterwards


def test_obstacles_and_sides():
    controller = reference_controller(False)
    controller.set_obstacles(np.array([[3.0, 0.02, 0.14, 0.14, 0.0]]))
    assert len(controller.obstacle_intervals) == 1
    controller.set_obstacle_side(0, pathmpc.PassSide.left)
    assert controller.obstacle_side(0) == pathmpc.PassSide.left
    r = controller.step((0.0, 0.0, 0.0), 0.5)
    assert r.status.usable
    with pytest.raises(IndexError):
        controller.set_obstacle_side(1, pathmpc.PassSide.left)
    with pytest.raises(ValueError, match=r"\(K, 5\)"):
        controller.set_obstacles(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="Obstacle.width"):
        controller.set_obstacles(np.array([[1.0, 0.0, 0.1, -1.0, 0.0]]))
    with pytest.raises(ValueError, match="Obstacle.width"):
        pathmpc.Obstacle(x=1.0, width=-1.0)
    controller.set_obstacles([])
    assert controller.obstacle_intervals == []


def test_bad_arguments():
    controller = reference_controller(False)
    for pose in [(0.0, 0.0), "abc", ["a", 0.0, 0.0], None]:
        with pytest.raises(TypeError, match="pose"):
            controller.step(pose, 0.5)
    for bad in [np.zeros((2, 5, 1)), np.zeros((3, 0)), np.zeros(5)]:
        with pytest.raises(ValueError, match=r"\(K, 5\)"):
            controller.set_obstacles(bad)
    with pytest.raises(TypeError, match="Obstacle"):
        controller.set_obstacles([(1.0, 0.0, 0.1, 0.1, 0.0)])
    with pytest.raises(ValueError, match="steering must be finite"):
        controller.reset(float("nan"))
    # set_path keeps a copy too; the plan starts again on the new path.
    other = pathmpc.ReferencePath(np.array([[0.0, 0.0], [10.0, 1.0]]))
    controller.set_path(other)
    assert controller.path.length == other.length
    assert controller.step((0.0, 0.0, 0.0), 0.5).status.usable
    # A combination that only the controller can judge (vehicle and settings together).
    settings = pathmpc.ControllerSettings(
        longitudinal=pathmpc.LongitudinalSettings(enabled=True, max_accel_increment=1.0))
    with pytest.raises(ValueError, match="max_accel_increment"):
        pathmpc.MpcController(pathmpc.VehicleParameters(max_decel=4.0),
                              pathmpc.ReferencePath(WAYPOINTS), settings)
