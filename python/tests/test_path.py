"""ReferencePath from arrays and CSV files, its evaluation, and Frenet coordinates both ways."""

import math

import numpy as np
import pytest

import pathmpc


def test_straight_line_is_exact():
    path = pathmpc.ReferencePath(np.array([[0.0, 0.0], [3.0, 4.0]]))
    assert path.length == pytest.approx(5.0, abs=1e-12)
    s = np.array([0.0, 1.0, 2.5, 5.0])
    xy = path.sample(s)[:, :2]
    np.testing.assert_allclose(xy, np.column_stack([0.6 * s, 0.8 * s]), atol=1e-12)
    np.testing.assert_allclose(path.heading(s), math.atan2(4, 3), atol=1e-12)
    np.testing.assert_allclose(path.curvature(s), 0.0, atol=1e-12)
    assert path.curvature(1.0) == pytest.approx(0.0, abs=1e-12)  # scalars too


def test_circle_has_its_curvature():
    t = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    r = 5.0
    path = pathmpc.ReferencePath(np.column_stack([r * np.cos(t), r * np.sin(t)]), closed=True)
    assert path.closed and path.length == pytest.approx(2 * np.pi * r, rel=1e-5)
    s = np.linspace(0, path.length, 37)
    np.testing.assert_allclose(path.curvature(s), 1 / r, rtol=1e-3)
    p = path.evaluate(1.0)
    assert math.hypot(p.x, p.y) == pytest.approx(r, rel=1e-5)


def test_widths_and_speed_limits():
    wp = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])
    path = pathmpc.ReferencePath(wp, width_right=np.array([1.0, 2.0, 2.0]),
                                 width_left=np.array([0.5, 0.5, 1.5]))
    assert path.has_widths
    assert path.width_right(2.5) == pytest.approx(1.5)
    assert path.width_left(7.5) == pytest.approx(1.0)
    path.set_speed_limits(np.array([2.0, 1.0, np.inf]))
    assert list(path.speed_limit(np.array([1.0, 6.0]))) == [2.0, 1.0]
    with pytest.raises(ValueError, match="both or neither"):
        pathmpc.ReferencePath(wp, width_right=np.ones(3))
    with pytest.raises(ValueError, match="limits for 3 waypoints"):
        path.set_speed_limits(np.ones(2))


def test_frenet_round_trip():
    path = pathmpc.ReferencePath(np.array([[-1.0, 0.0], [5.0, 0.0], [12.0, 1.5]]))
    projector = pathmpc.FrenetProjector(path)
    for s, e_y, e_psi in [(0.5, 0.1, 0.05), (6.0, -0.3, -0.2), (11.0, 0.2, 0.4)]:
        pose = path.to_pose(pathmpc.FrenetState(s, e_y, e_psi))
        for r in (path.to_frenet(pose), projector.project(pose), projector.project(pose, s)):
            assert r.status == pathmpc.ProjectionStatus.ok and r.status.usable
            assert (r.state.s, r.state.e_y, r.state.e_psi) == pytest.approx((s, e_y, e_psi),
                                                                             abs=1e-9)
    far = path.to_frenet(pathmpc.Pose2(3.0, 5.0, 0.0))
    assert far.status == pathmpc.ProjectionStatus.too_far_from_path
    assert path.to_frenet(pathmpc.Pose2(float("nan"), 0, 0)).status == \
        pathmpc.ProjectionStatus.invalid_input


def test_bad_paths_and_arguments():
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        pathmpc.ReferencePath(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="at least 2 waypoints"):
        pathmpc.ReferencePath(np.zeros((1, 2)))
    with pytest.raises(ValueError):
        pathmpc.ReferencePath(np.array([[0.0, 0.0], [np.nan, 1.0]]))
    path = pathmpc.ReferencePath(np.array([[0.0, 0.0], [1.0, 0.0]]))
    with pytest.raises(ValueError, match="s must be finite"):
        path.evaluate(float("nan"))
    with pytest.raises(ValueError, match="s must be finite"):
        path.curvature(np.array([0.0, np.inf]))
    with pytest.raises(ValueError, match="must be finite"):
        path.to_pose(pathmpc.FrenetState(0.0, float("nan"), 0.0))


def test_csv(source_dir, tmp_path):
    data = source_dir / "tests" / "fuzz" / "data"
    ring = pathmpc.ReferencePath.from_csv(str(data / "ring4.csv"), closed=True)
    assert ring.closed and ring.length > 0
    scaled = pathmpc.ReferencePath.from_csv(str(data / "ring4.csv"), closed=True, scale=0.1)
    assert scaled.length == pytest.approx(0.1 * ring.length, rel=1e-6)
    with pytest.raises(ValueError, match="not a number"):
        pathmpc.ReferencePath.from_csv(str(data / "malformed.csv"))
    with pytest.raises(ValueError, match="cannot open"):
        pathmpc.ReferencePath.from_csv(str(tmp_path / "missing.csv"))
    with pytest.raises(ValueError, match="scale"):
        pathmpc.ReferencePath.from_csv(str(data / "ring4.csv"), scale=-1.0)
