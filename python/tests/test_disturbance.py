"""Offset-free tracking through the module (docs/formulation.md §20): the estimator's settings
and bounds, a steering offset removed in closed loop, the estimate's status and its API."""

import math

import numpy as np
import pytest

import pathmpc


def straight():
    return pathmpc.ReferencePath(np.array([[-1.0, 0.0], [80.0, 0.0]]))


def run(estimator, bias=math.radians(2.0), steps=400):
    # The 1:10 car at 1 m/s; the plant's road wheels at the command + bias (the offset as a shift
    # of the command: the plant has no lag here).
    s = pathmpc.ControllerSettings(disturbance=pathmpc.DisturbanceSettings(enabled=estimator))
    c = pathmpc.MpcController(pathmpc.VehicleParameters(), straight(), s)
    plant = pathmpc.Plant()
    plant.reset(pathmpc.Pose2(0.0, 0.0, 0.0))
    e_y = []
    for _ in range(steps):
        r = c.step(plant.measured_pose, 1.0)
        e_y.append(r.frenet.e_y)
        plant.step(r.steering + bias, 1.0, 0.05)
    return c, r, np.array(e_y)


def test_settings_and_bounds():
    d = pathmpc.DisturbanceSettings()
    assert not d.enabled and d.max_steer_offset == pytest.approx(0.1)
    with pytest.raises(ValueError, match=r"DisturbanceSettings\.position_noise"):
        d.position_noise = 0.0
    with pytest.raises(ValueError, match=r"DisturbanceSettings\.max_steer_offset"):
        pathmpc.DisturbanceSettings(max_steer_offset=1.0)
    s = pathmpc.ControllerSettings(disturbance={"enabled": True, "steer_offset_rate": 0.01})
    assert s.disturbance.enabled and s.disturbance.steer_offset_rate == 0.01


def test_a_steering_offset_is_removed():
    _, r_off, off = run(False)
    c, r_on, on = run(True)
    # Without the estimator a 2 deg offset leaves ~7.8 mm; with it none (the last 5 s).
    assert np.max(np.abs(off[-100:])) > 5e-3
    assert np.max(np.abs(on[-100:])) < 0.5e-3
    assert r_on.disturbance.steer_offset == pytest.approx(math.radians(2.0), abs=1e-3)
    assert r_on.disturbance_status == pathmpc.DisturbanceStatus.updated
    assert r_off.disturbance_status == pathmpc.DisturbanceStatus.off
    assert c.disturbance.steer_offset == r_on.disturbance.steer_offset


def test_set_and_reset_the_estimate():
    s = pathmpc.ControllerSettings(disturbance={"enabled": True})
    c = pathmpc.MpcController(pathmpc.VehicleParameters(), straight(), s)
    c.set_disturbance(pathmpc.Disturbance(steer_offset=0.02, lateral_drift=-0.01))
    assert c.disturbance.steer_offset == 0.02 and c.disturbance.lateral_drift == -0.01
    with pytest.raises(ValueError, match="steer_offset must be finite and within"):
        c.set_disturbance(pathmpc.Disturbance(steer_offset=0.5))
    with pytest.raises(ValueError, match="lateral_drift"):
        c.set_disturbance(pathmpc.Disturbance(lateral_drift=float("nan")))
    c.reset()
    assert c.disturbance.steer_offset == 0.02
    c.reset_disturbance()
    assert c.disturbance.steer_offset == 0.0
    off = pathmpc.MpcController(pathmpc.VehicleParameters(), straight())
    with pytest.raises(ValueError, match="is off"):
        off.set_disturbance(pathmpc.Disturbance())
