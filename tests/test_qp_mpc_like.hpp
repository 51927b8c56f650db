// A condensed MPC-like QP for the QP solver tests and benchmarks (no test framework needed).
#pragma once

#include <pathmpc/qp/problem.hpp>

#include <Eigen/Dense>

#include <limits>
#include <vector>

namespace pathmpc_test {

/// A condensed MPC-like QP (steering-increment chain of a lateral error model, Np steps, two soft
/// slacks): n = Np + 2 variables, m = 4 Np rows (steering upper/lower, lateral upper/lower), H and
/// A constant, g and the row bounds from the initial state and the corridor.
struct MpcLikeQp {
  int np;
  pathmpc::QpProblem<double> qp;
  Eigen::MatrixXd gy, gu, phiy, phiu, fx;
  double umax = 0.5236, dumax = 0.05236;

  explicit MpcLikeQp(int horizon) : np(horizon) {
    const double v = 0.5, T = 0.05, l = 0.32;
    const int n = np + 2, m = 4 * np;
    qp.resize(n, m);
    Eigen::Matrix3d A;
    A << 1, v * T, 0, 0, 1, v * T / l, 0, 0, 1;
    const Eigen::Vector3d B(0, 0, 1);
    Eigen::MatrixXd gpsi = Eigen::MatrixXd::Zero(np, np), phipsi(np, 3);
    gy = gu = Eigen::MatrixXd::Zero(np, np);
    phiy.resize(np, 3);
    phiu.resize(np, 3);
    Eigen::Matrix3d Ak = A;
    std::vector<Eigen::Vector3d> AkB(static_cast<std::size_t>(np));
    Eigen::Vector3d b = B;
    for (int k = 0; k < np; ++k) {
      AkB[static_cast<std::size_t>(k)] = b;  // A^k B
      b = A * b;
    }
    for (int k = 0; k < np; ++k) {
      phiy.row(k) = Ak.row(0);
      phipsi.row(k) = Ak.row(1);
      phiu.row(k) = Ak.row(2);
      Ak = A * Ak;
      for (int i = 0; i <= k; ++i) {
        const Eigen::Vector3d& c = AkB[static_cast<std::size_t>(k - i)];
        gy(k, i) = c(0);
        gpsi(k, i) = c(1);
        gu(k, i) = c(2);
      }
    }
    const double q1 = 0.8, q2 = 0.03, q4 = 0.05, r = 0.1, rho2 = 1e3;
    qp.H.topLeftCorner(np, np) =
        2.0 * (q1 * gy.transpose() * gy + q2 * gpsi.transpose() * gpsi + q4 * gu.transpose() * gu +
               r * Eigen::MatrixXd::Identity(np, np));
    qp.H(np, np) = rho2;
    qp.H(np + 1, np + 1) = rho2;
    fx = 2.0 *
         (q1 * gy.transpose() * phiy + q2 * gpsi.transpose() * phipsi + q4 * gu.transpose() * phiu);
    for (int k = 0; k < np; ++k) {
      qp.A.row(k).head(np) = gu.row(k);
      qp.A(k, np) = -1.0;
      qp.A.row(np + k).head(np) = gu.row(k);
      qp.A(np + k, np) = 1.0;
      qp.A.row(2 * np + k).head(np) = gy.row(k);
      qp.A(2 * np + k, np + 1) = -1.0;
      qp.A.row(3 * np + k).head(np) = gy.row(k);
      qp.A(3 * np + k, np + 1) = 1.0;
      qp.lb(k) = -dumax;
      qp.ub(k) = dumax;
    }
    qp.lb(np) = qp.lb(np + 1) = 0.0;
  }

  /// Initial state (e_y, e_psi, u) and corridor lo <= e_y,k <= hi.
  void update(const Eigen::Vector3d& x0, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
    const double inf = std::numeric_limits<double>::infinity();
    qp.g.head(np) = fx * x0;
    qp.g(np) = qp.g(np + 1) = 10.0;
    for (int k = 0; k < np; ++k) {
      const double pu = phiu.row(k).dot(x0), py = phiy.row(k).dot(x0);
      qp.lbA(k) = -inf;
      qp.ubA(k) = umax - pu;
      qp.lbA(np + k) = -umax - pu;
      qp.ubA(np + k) = inf;
      qp.lbA(2 * np + k) = -inf;
      qp.ubA(2 * np + k) = hi(k) - py;
      qp.lbA(3 * np + k) = lo(k) - py;
      qp.ubA(3 * np + k) = inf;
    }
  }

  /// The working set of the previous step moved one stage ahead (what an MPC controller does):
  /// stage k takes the entry of stage k + 1, the last stage keeps its own; slacks unchanged.
  template <typename WorkingSet>
  WorkingSet shifted(const WorkingSet& ws) const {
    WorkingSet out = ws;
    shift_into(ws, out);
    return out;
  }
  /// The same into preallocated storage (out.size() == ws.size(), out != ws).
  template <typename WorkingSet>
  void shift_into(const WorkingSet& ws, WorkingSet& out) const {
    const int n = np + 2;
    out = ws;
    for (int k = 0; k + 1 < np; ++k) {
      out(k) = ws(k + 1);
      for (int grp = 0; grp < 4; ++grp) out(n + grp * np + k) = ws(n + grp * np + k + 1);
    }
  }

  /// Plant step with the first increment (the model itself).
  static Eigen::Vector3d step(const Eigen::Vector3d& x0, double du) {
    const double v = 0.5, T = 0.05, l = 0.32;
    Eigen::Vector3d x;
    x << x0(0) + v * T * x0(1), x0(1) + v * T / l * x0(2), x0(2) + du;
    return x;
  }
};

}  // namespace pathmpc_test
