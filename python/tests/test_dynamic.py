"""The dynamic single-track model through the module (docs/formulation.md §18): its settings,
the measured lateral motion, and a closed loop against the single-track plant."""

import math

import numpy as np
import pytest

import pathmpc


def bmw():
    # CommonRoad's BMW 320i (docs/tuning.md, "Tyres").
    return pathmpc.VehicleParameters(
        wheelbase=2.5789, width=1.61, length=4.51, rear_overhang=0.9, max_steer=0.9,
        max_steer_rate=1.0, steer_time_constant=0.05, max_accel=2.0, max_decel=5.0,
        max_lat_accel=4.0, mass=1093.3, yaw_inertia=1791.6, cg_to_rear_axle=1.4227,
        cg_height=0.6137, cornering_stiffness_front=129697.0, cornering_stiffness_rear=105400.0,
        friction=1.0489)


def circle(radius=80.0, n=200):
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([radius * np.sin(a), radius * (1 - np.cos(a))])


def test_settings_and_bounds():
    s = pathmpc.ControllerSettings(model=pathmpc.ModelKind.dynamic, dynamic_blend_speed=3.0)
    assert s.model == pathmpc.ModelKind.dynamic and s.to_dict()["model"] == pathmpc.ModelKind.dynamic
    with pytest.raises(ValueError, match="dynamic_blend_speed"):
        s.dynamic_blend_speed = 0.0
    with pytest.raises(ValueError, match="cg_to_rear_axle"):
        pathmpc.VehicleParameters(wheelbase=0.32, cg_to_rear_axle=0.4)
    with pytest.raises(ValueError, match="cornering_stiffness_front"):
        pathmpc.VehicleParameters(cornering_stiffness_front=-1.0)
    with pytest.raises(ValueError, match="lateral_headroom"):
        pathmpc.LongitudinalSettings(lateral_headroom=1.0)


def test_measured_motion_is_used_and_bad_values_are_a_status():
    path = pathmpc.ReferencePath(circle(), closed=True)
    s = pathmpc.ControllerSettings(model=pathmpc.ModelKind.dynamic, horizon=30,
                                   discretisation=pathmpc.Discretisation.exact)
    c = pathmpc.MpcController(bmw(), path, s)
    r = c.step((0.0, 0.0, 0.0), 15.0, wheel_angle=0.03, lateral_velocity=-0.05, yaw_rate=0.18)
    assert r.status.usable
    assert r.lateral_velocity == -0.05 and r.yaw_rate == 0.18
    assert r.predicted_yaw_rate.shape == (30,) and r.predicted_lateral_velocity.shape == (30,)
    # On the 80 m circle at 15 m/s the plan settles towards the steady yaw rate v / R.
    assert r.predicted_yaw_rate[-1] == pytest.approx(15.0 / 80.0, rel=0.05)
    bad = c.step((0.0, 0.0, 0.0), 15.0, yaw_rate=float("nan"))
    assert bad.status == pathmpc.ControllerStatus.invalid_input
    # Not measured: the previous step's prediction is the estimate, finite.
    r = c.step((0.0, 0.0, 0.0), 15.0)
    assert math.isfinite(r.yaw_rate) and math.isfinite(r.lateral_velocity)


def test_closed_loop_against_the_single_track_plant():
    path = pathmpc.ReferencePath(circle(), closed=True, width_right=np.full(200, 4.0),
                                 width_left=np.full(200, 4.0))
    results = {}
    for model in (pathmpc.ModelKind.kinematic, pathmpc.ModelKind.dynamic):
        s = pathmpc.ControllerSettings(
            model=model, horizon=30, linearisation=pathmpc.Linearisation.moving,
            discretisation=pathmpc.Discretisation.exact,
            longitudinal={"enabled": True, "cruise_speed": 17.0})
        c = pathmpc.MpcController(bmw(), path, s)
        plant = pathmpc.Plant(pathmpc.PlantSettings(vehicle=bmw(),
                                                    model=pathmpc.PlantModel.single_track))
        plant.reset(pathmpc.Pose2(0.0, 0.0, 0.0))
        out = pathmpc.run_closed_loop(
            c, plant, path, pathmpc.SimulationSettings(distance=300.0, max_time=60.0,
                                                       measure_steering=True, measure_motion=True))
        assert out["completed"]
        log = out["log"]
        late = log["s"] > 150.0  # on the circle at the cruise speed
        results[model] = np.max(np.abs(log["e_y"][late]))
        assert np.all(log["grip_usage"] < 1.0)
        assert out["metrics"]["peak_grip_usage"] == pytest.approx(np.max(log["grip_usage"]))
    # 17 m/s on 80 m: 3.6 m/s^2, the rear axle slips out ~0.3 m with the kinematic model.
    assert results[pathmpc.ModelKind.dynamic] < 0.02
    assert results[pathmpc.ModelKind.kinematic] > 5 * results[pathmpc.ModelKind.dynamic]
