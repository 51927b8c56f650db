"""The QP binding: KKT conditions on random problems (checked here, independently of the solver),
a brute-force check on small ones, statuses on infeasible and nonconvex input, ValueError with a
clear message for bad shapes and NaN, warm starts, and the QPS reader and writer."""

import itertools

import numpy as np
import pytest

import pathmpc


def random_qp(rng, n, m, equalities=0):
    M = rng.normal(size=(n, n))
    H = M @ M.T + 0.1 * np.eye(n)
    g = rng.normal(size=n)
    A = rng.normal(size=(m, n))
    x0 = rng.normal(size=n)  # a feasible point
    ax0 = A @ x0
    lbA = ax0 - rng.uniform(0.0, 1.0, size=m)
    ubA = ax0 + rng.uniform(0.0, 1.0, size=m)
    lbA[:equalities] = ubA[:equalities] = ax0[:equalities]
    ubA[equalities::3] = np.inf
    lb = x0 - rng.uniform(0.1, 2.0, size=n)
    ub = x0 + rng.uniform(0.1, 2.0, size=n)
    ub[::4] = np.inf
    return H, g, A, lb, ub, lbA, ubA


def assert_kkt(H, g, A, lb, ub, lbA, ubA, r, tol=1e-7):
    x, y, yb = r.x, r.y_rows, r.y_bounds
    scale = 1.0 + np.abs(g).max() + np.abs(H).max()
    # Stationarity: H x + g + A' y + y_b = 0.
    assert np.abs(H @ x + g + A.T @ y + yb).max() <= tol * scale
    # Primal feasibility.
    ax = A @ x
    assert np.all(ax >= lbA - tol * (1 + np.abs(lbA))) and np.all(ax <= ubA + tol * (1 + np.abs(ubA)))
    assert np.all(x >= lb - tol * (1 + np.abs(lb))) and np.all(x <= ub + tol * (1 + np.abs(ub)))
    # Dual signs and complementarity: y <= 0 only at the lower bound, >= 0 only at the upper.
    for v, lo, up, val in ((y, lbA, ubA, ax), (yb, lb, ub, x)):
        at_lo = np.abs(val - lo) <= 1e-6 * (1 + np.abs(lo))
        at_up = np.abs(val - up) <= 1e-6 * (1 + np.abs(up))
        assert np.all(v[~at_lo] >= -tol * scale)
        assert np.all(v[~at_up] <= tol * scale)
    assert abs(r.objective - (0.5 * x @ H @ x + g @ x)) <= 1e-9 * (1 + abs(r.objective))


@pytest.mark.parametrize("seed", range(20))
def test_random_problems_satisfy_kkt(seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 25)), int(rng.integers(0, 40))
    H, g, A, lb, ub, lbA, ubA = random_qp(rng, n, m, equalities=min(m, int(rng.integers(0, 3))))
    r = pathmpc.solve_qp(H, g, A, lb, ub, lbA, ubA)
    assert r.status == pathmpc.QpStatus.optimal and r.usable
    assert_kkt(H, g, A, lb, ub, lbA, ubA, r)
    assert r.working_set.shape == (n + m,) and r.working_set.dtype == np.int8
    # Warm-started from its own working set the same problem needs no change of it.
    again = pathmpc.solve_qp(H, g, A, lb, ub, lbA, ubA, working_set=r.working_set)
    assert again.iterations == 0
    np.testing.assert_allclose(again.x, r.x, atol=1e-10)


def brute_force(H, g, A, lo, up):
    """Minimum over every choice of active rows (each at its lower or upper bound): the
    equality-constrained minima that are feasible, the smallest objective wins."""
    m, n = A.shape
    best = None
    for active in itertools.product((None, "lo", "up"), repeat=m):
        rows = [i for i in range(m) if active[i]]
        if len(rows) > n:
            continue
        b = np.array([lo[i] if active[i] == "lo" else up[i] for i in rows])
        if not np.all(np.isfinite(b)):
            continue
        C = A[rows]
        K = np.block([[H, C.T], [C, np.zeros((len(rows), len(rows)))]])
        try:
            sol = np.linalg.solve(K, np.concatenate([-g, b]))
        except np.linalg.LinAlgError:
            continue
        x = sol[:n]
        if np.all(A @ x >= lo - 1e-9) and np.all(A @ x <= up + 1e-9):
            f = 0.5 * x @ H @ x + g @ x
            if best is None or f < best[0] - 1e-12:
                best = (f, x)
    return best


@pytest.mark.parametrize("seed", range(10))
def test_small_problems_equal_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    n, m = 3, 5
    H, g, A, _, _, lbA, ubA = random_qp(rng, n, m)
    r = pathmpc.solve_qp(H, g, A, lbA=lbA, ubA=ubA)
    f, x = brute_force(H, g, A, lbA, ubA)
    assert r.status == pathmpc.QpStatus.optimal
    np.testing.assert_allclose(r.x, x, atol=1e-8)
    assert abs(r.objective - f) <= 1e-9 * (1 + abs(f))


def test_solver_object_warm_starts_a_sequence():
    rng = np.random.default_rng(3)
    H, g, A, lb, ub, lbA, ubA = random_qp(rng, 10, 15)
    qp = pathmpc.QpProblem(H, g, A, lb, ub, lbA, ubA)
    solver = pathmpc.QpSolver(qp.n, qp.m)
    cold = solver.solve(qp)
    for _ in range(5):
        qp.g = qp.g + 0.01 * rng.normal(size=qp.n)
        warm = solver.solve(qp, pathmpc.UPDATE_GRADIENT)
        reference = pathmpc.solve_qp(qp.H, qp.g, qp.A, qp.lb, qp.ub, qp.lbA, qp.ubA)
        np.testing.assert_allclose(warm.x, reference.x, atol=1e-9)
        assert_kkt(qp.H, qp.g, qp.A, qp.lb, qp.ub, qp.lbA, qp.ubA, warm)
    assert cold.iterations > 0
    solver.clear_working_set()
    assert not solver.working_set.any()
    with pytest.raises(ValueError, match="working_set: expected 25 entries"):
        solver.working_set = np.zeros(3, dtype=np.int8)
    with pytest.raises(ValueError, match="the problem has n = 2"):
        solver.solve(pathmpc.QpProblem(np.eye(2), np.zeros(2)))


def test_statuses_of_infeasible_and_nonconvex_problems():
    # x0 >= 1 and x0 + x1 <= 0 with x1 >= 0: no point satisfies all three.
    r = pathmpc.solve_qp(np.eye(2), np.zeros(2), np.array([[1.0, 1.0]]), lb=[1.0, 0.0],
                         ubA=[0.0])
    assert r.status == pathmpc.QpStatus.infeasible and not r.usable
    r = pathmpc.solve_qp(np.diag([1.0, -1.0]), np.zeros(2), lb=[-1, -1], ub=[1, 1])
    assert r.status == pathmpc.QpStatus.nonconvex
    # Semidefinite H (an LP in x1) is solved by the proximal iterations.
    r = pathmpc.solve_qp(np.diag([1.0, 0.0]), np.array([0.0, 1.0]), lb=[-1, -2], ub=[1, 2])
    assert r.status == pathmpc.QpStatus.optimal
    np.testing.assert_allclose(r.x, [0.0, -2.0], atol=1e-8)
    r = pathmpc.solve_qp(np.eye(3), np.ones(3), settings=pathmpc.QpSettings(max_iterations=1),
                         A=np.eye(3), lbA=[1, 1, 1])
    assert r.status == pathmpc.QpStatus.iteration_limit


@pytest.mark.parametrize("kwargs,message", [
    (dict(H=np.eye(2), g=np.zeros(3)), "g: expected 2 entries, got 3"),
    (dict(H=np.ones((2, 3)), g=np.zeros(2)), "H: expected a square array"),
    (dict(H=np.eye(2), g=np.zeros(2), A=np.ones((1, 3))), "A: expected 2 columns"),
    (dict(H=np.eye(2), g=np.zeros(2), A=np.ones((0, 5))), "A: expected 2 columns"),
    (dict(H=np.eye(2), g=np.zeros(2), A=np.ones((1, 2)), lbA=[0, 0]), "lbA: expected 1 entries"),
    (dict(H=np.eye(2), g=np.zeros(2), lb=[0.0]), "lb: expected 2 entries, got 1"),
    (dict(H=np.array([[1.0, np.nan], [np.nan, 1.0]]), g=np.zeros(2)), "H: must be finite"),
    (dict(H=np.eye(2), g=np.array([np.inf, 0.0])), "g: must be finite"),
    (dict(H=np.eye(2), g=np.zeros(2), A=np.array([[np.nan, 1.0]])), "A: must be finite"),
    (dict(H=np.eye(2), g=np.zeros(2), lb=[np.nan, 0.0]), r"lb\[0\] is NaN"),
    (dict(H=np.eye(2), g=np.zeros(2), lb=[1.0, 0.0], ub=[0.0, 1.0]), r"lb\[0\] = 1.* > ub\[0\]"),
    (dict(H=np.array([[1.0, 0.5], [0.0, 1.0]]), g=np.zeros(2)), "H: must be symmetric"),
])
def test_bad_input_raises_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        pathmpc.solve_qp(**kwargs)


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError):
        pathmpc.solve_qp("H", np.zeros(2))
    with pytest.raises(TypeError):
        pathmpc.solve_qp(np.zeros((2, 2, 2)), np.zeros(2))


def test_qps_round_trip(tmp_path):
    rng = np.random.default_rng(5)
    H, g, A, lb, ub, lbA, ubA = random_qp(rng, 6, 8, equalities=2)
    qp = pathmpc.QpProblem(H, g, A, lb, ub, lbA, ubA, objective_constant=1.5)
    pathmpc.write_qps(str(tmp_path / "p.qps"), qp, "RANDOM")
    data = pathmpc.read_qps(str(tmp_path / "p.qps"))
    assert data.name == "RANDOM"
    back = data.problem
    for name in ("H", "g", "A", "lb", "ub", "lbA", "ubA"):
        np.testing.assert_array_equal(getattr(back, name), getattr(qp, name), err_msg=name)
    assert back.objective_constant == 1.5
    assert len(data.variable_names) == 6 and len(data.row_names) == 8
    r = pathmpc.QpSolver(back.n, back.m).solve(back)
    assert abs(r.objective - (pathmpc.solve_qp(H, g, A, lb, ub, lbA, ubA).objective + 1.5)) < 1e-9


def test_qps_files_of_the_repository(source_dir, tmp_path):
    data = pathmpc.read_qps(str(source_dir / "tests" / "data" / "maros_meszaros" / "HS21.SIF"))
    p = data.problem
    r = pathmpc.QpSolver(p.n, p.m).solve(p)
    assert r.status == pathmpc.QpStatus.optimal
    assert abs(r.objective - (-99.96)) < 1e-6  # HS21's optimum (Maros-Meszaros table)
    with pytest.raises(ValueError, match="QPS line"):
        bad = tmp_path / "bad.qps"
        bad.write_text("NAME X\nROWS\n N OBJ\nCOLUMNS\n C1 OBJ notanumber\nENDATA\n")
        pathmpc.read_qps(str(bad))
    with pytest.raises(ValueError, match="cannot open"):
        pathmpc.read_qps(str(tmp_path / "missing.qps"))


def test_working_sets_are_checked_and_copied():
    H, g = np.eye(2), np.array([-2.0, 0.5])
    for bad, message in [([300, 0], "working_set\\[0\\] = 300"), ([0.5, 0], "working_set\\[0\\]"),
                         ([0, 0, 0], "expected 2 entries")]:
        with pytest.raises(ValueError, match=message):
            pathmpc.solve_qp(H, g, lb=[-1, -1], ub=[1, 1], working_set=np.array(bad))
    r = pathmpc.solve_qp(H, g, lb=[-1, -1], ub=[1, 1], working_set=[1, 0])
    np.testing.assert_allclose(r.x, [1.0, -0.5])
    assert list(r.working_set) == [1, 0]
    solver = pathmpc.QpSolver(2, 0)
    before = solver.working_set
    solver.solve(pathmpc.QpProblem(H, g, lb=[-1, -1], ub=[1, 1]))
    assert list(before) == [0, 0] and list(solver.working_set) == [1, 0]  # a copy, not a view


def test_problem_arrays_are_copies():
    qp = pathmpc.QpProblem(np.eye(2), np.ones(2))
    h = qp.H
    qp.H = np.zeros((300, 300))  # the old storage is freed: a view would now dangle
    np.testing.assert_array_equal(h, np.eye(2))
    qp.g[0] = 5.0  # changes a copy: assign whole arrays
    assert qp.g[0] == 1.0
    with pytest.raises(ValueError, match="objective_constant"):
        pathmpc.QpProblem(np.eye(2), np.ones(2), objective_constant=float("nan"))
