"""The QP solver from Python: a small box-constrained least-squares problem, solved once cold and
then warm-started along a sequence of changing targets (as an MPC loop does), with the
KKT conditions checked by numpy.

    PYTHONPATH=build/python python3 examples/python/qp_solver.py
"""

import argparse

import numpy as np

import pathmpc


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="(unused; for the test driver)")
    parser.parse_args()

    # min |M x - b|^2 / 2 s.t. -1 <= x <= 1, sum(x) <= 2: H = M'M, g = -M'b.
    rng = np.random.default_rng(0)
    n = 8
    M = rng.normal(size=(12, n))
    H = M.T @ M
    A = np.ones((1, n))
    qp = pathmpc.QpProblem(H, np.zeros(n), A, lb=-np.ones(n), ub=np.ones(n), ubA=[2.0])
    solver = pathmpc.QpSolver(qp.n, qp.m)
    for k in range(5):
        b = 3.0 * np.sin(0.3 * k + np.arange(12))
        qp.g = -M.T @ b
        r = solver.solve(qp, pathmpc.UPDATE_GRADIENT if k else pathmpc.UPDATE_ALL)
        stationarity = np.abs(H @ r.x + qp.g + A.T @ r.y_rows + r.y_bounds).max()
        active = int(np.count_nonzero(r.working_set))
        print(f"step {k}: {r.status.name}, {r.iterations} working-set changes, {active} active, "
              f"objective {r.objective:.6f}, |KKT| {stationarity:.1e}, {r.solve_time_us:.1f} us")
        assert r.status == pathmpc.QpStatus.optimal and stationarity < 1e-9

    # Infeasible input is a status, malformed input an exception.
    r = pathmpc.solve_qp(np.eye(2), np.zeros(2), lb=[1.0, 1.0], A=np.ones((1, 2)), ubA=[1.0])
    print("x >= 1, y >= 1, x + y <= 1:", r.status.name)
    try:
        pathmpc.solve_qp(np.eye(2), np.zeros(3))
    except ValueError as e:
        print("bad shape:", e)


if __name__ == "__main__":
    main()
