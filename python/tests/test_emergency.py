"""Obstacles that appear late: emergency_braking from Python, the scenario key
obstacles[].appear_time_s, and the Monte Carlo class surprise, with the same names as in C++."""

import json

import numpy as np
import pytest

import pathmpc


def test_a_wall_nearer_than_the_braking_distance_is_emergency_braking():
    # 1:10 car at 1 m/s (a stop needs 1 / (2 * 4) = 0.125 m), wall face 0.1 m ahead of the front.
    vehicle = pathmpc.VehicleParameters()
    settings = pathmpc.ControllerSettings(safety_margin=0.01)
    settings.longitudinal.enabled = True
    road = pathmpc.ReferencePath(np.array([[-1.0, 0.0], [30.0, 0.0]]), width_right=np.full(2, 1.0),
                                 width_left=np.full(2, 1.0))
    controller = pathmpc.MpcController(vehicle, road, settings)
    assert controller.step((0.0, 0.0, 0.0), 1.0).status == pathmpc.ControllerStatus.optimal
    front = vehicle.length - vehicle.rear_overhang
    controller.set_obstacles([pathmpc.Obstacle(x=front + 0.1 + 0.15, y=0.0, length=0.3,
                                               width=2.4)])
    r = controller.step((0.0, 0.0, 0.0), 1.0)
    assert r.status == pathmpc.ControllerStatus.emergency_braking
    assert r.status.usable
    assert r.acceleration == -vehicle.max_decel
    assert r.motion == pathmpc.MotionStatus.stopping
    # The prediction's speed is that braking's: v^2 = v0^2 - 2 a s at the nodes.
    s = (np.arange(settings.horizon) + 1) * r.ds
    expected = np.sqrt(np.maximum(1.0 - 2 * vehicle.max_decel * s, 0.0))
    assert np.allclose(r.predicted_speed, expected, atol=1e-12)
    # Far enough ahead (1 m), the same wall is a plain stop.
    controller.set_obstacles([pathmpc.Obstacle(x=front + 1.0 + 0.15, y=0.0, length=0.3,
                                               width=2.4)])
    r = controller.step((0.0, 0.0, 0.0), 1.0)
    assert r.status == pathmpc.ControllerStatus.optimal
    assert r.motion == pathmpc.MotionStatus.stopping


def test_the_step_reports_the_actual_acceleration_through_the_lag():
    # A 0.3 s acceleration lag declared: the estimate of the actual acceleration at the next
    # measurement is the first command through the lag, a (1 - exp(-Ts / tau)).
    vehicle = pathmpc.VehicleParameters(accel_time_constant=0.3)
    settings = pathmpc.ControllerSettings()
    settings.longitudinal.enabled = True
    settings.longitudinal.cruise_speed = 2.0
    road = pathmpc.ReferencePath(np.array([[-1.0, 0.0], [30.0, 0.0]]))
    controller = pathmpc.MpcController(vehicle, road, settings)
    first = controller.step((0.0, 0.0, 0.0), 0.5)
    assert first.actual_acceleration == 0.0
    second = controller.step((0.025, 0.0, 0.0), 0.5)
    lagged = first.acceleration * -np.expm1(-settings.sample_time / 0.3)
    assert second.actual_acceleration == pytest.approx(lagged, rel=1e-9)


def test_appear_time_is_a_scenario_key():
    scenario = {
        "path": {"waypoints": [[-1.0, 0.0], [20.0, 0.0]]},
        "road": {"left_m": 1.0, "right_m": 1.0},
        "speed_m_s": 1.0,
        "obstacles": [{"x_m": 3.0, "y_m": 0.0, "length_m": 0.3, "width_m": 2.4,
                       "appear_time_s": 1.0}],
        "controller": {"longitudinal": True, "safety_margin_m": 0.01},
        "simulation": {"distance_m": 10.0, "max_time_s": 20.0},
    }
    sc = pathmpc.parse_scenario(json.dumps(scenario))
    assert sc.appear_time_s == [1.0]
    result = pathmpc.run_scenario(sc)
    summary = result["summary"]
    # Driving for the first second, then a stop before the wall; no emergency (1.2 m ahead).
    assert summary["status_counts"].get("emergency_braking", 0) == 0
    assert summary["collisions"] == 0
    assert summary["outcome"] == "stopped"
    assert result["log"]["motion"][10] == "driving"
    assert result["log"]["motion"][-1] == "stopped"
    try:
        pathmpc.parse_scenario(json.dumps(dict(scenario, obstacles=[
            {"x_m": 3.0, "y_m": 0.0, "appear_time_s": -1.0}])))
        raise AssertionError("a negative appear_time_s was accepted")
    except pathmpc.ScenarioError as e:
        assert e.key == "obstacles[0].appear_time_s"


def test_surprise_class_from_python():
    g = pathmpc.GeneratorSettings(surprise_speed_m_s=(1.0, 2.0))
    scene = pathmpc.generate_scene(g, pathmpc.MismatchClass.surprise, 5)
    assert scene.surprise_kind in ("obstacle", "wall", "gaps_2", "gaps_3")
    assert scene.surprise_appear_time_s == 1.0
    assert 1.0 <= scene.speed_m_s <= 2.0
    outcome = pathmpc.run_scene(scene)
    assert outcome.surprise is not None
    assert not outcome.surprise.failure
    assert outcome.surprise.impact_speed_bound_m_s >= 0.05
    ideal = pathmpc.run_scene(pathmpc.generate_scene(g, pathmpc.MismatchClass.ideal, 5))
    assert ideal.surprise is None
