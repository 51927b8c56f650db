// Shared helpers of the QP solver tests: random QPs with a known optimum (built from chosen KKT
// conditions) and an independent KKT checker (long double, from the problem data only).
#pragma once

#include "test_helpers.hpp"

#include "test_qp_mpc_like.hpp"

#include <pathmpc/qp/problem.hpp>
#include <pathmpc/qp/qps.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

namespace pathmpc_test {

using Eigen::MatrixXd;
using Eigen::VectorXd;

inline double normal(std::mt19937_64& g) { return std::normal_distribution<double>(0.0, 1.0)(g); }
inline int uniform_int(std::mt19937_64& g, int lo, int hi) {
  return std::uniform_int_distribution<int>(lo, hi)(g);
}
inline bool coin(std::mt19937_64& g, double p) { return uniform(g, 0.0, 1.0) < p; }

/// Number of random QPs for the large randomised tests: default, or PATHMPC_QP_RANDOM_COUNT.
inline int random_count(int default_count) {
  const char* s = std::getenv("PATHMPC_QP_RANDOM_COUNT");
  if (s && *s) {
    const long v = std::strtol(s, nullptr, 10);
    if (v > 0) return static_cast<int>(v);
  }
  return default_count;
}

/// A random orthogonal matrix: Gram-Schmidt (twice) on a Gaussian matrix.
inline MatrixXd random_orthogonal(std::mt19937_64& g, int n) {
  MatrixXd Q(n, n);
  for (int j = 0; j < n; ++j) {
    VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = normal(g);
    for (int pass = 0; pass < 2; ++pass) {
      for (int k = 0; k < j; ++k) v -= Q.col(k).dot(v) * Q.col(k);
    }
    Q.col(j) = v / v.norm();
  }
  return Q;
}

/// H = U diag(d) U' with eigenvalues log-spaced over [scale / cond, scale] (shuffled);
/// rank_deficit of them set to zero (positive semidefinite H). U is a product of four random
/// Householder reflections (dense H, exact eigenvalues, O(n^2)).
inline MatrixXd random_hessian(std::mt19937_64& g, int n, double cond, double scale,
                               int rank_deficit = 0) {
  VectorXd d(n);
  for (int i = 0; i < n; ++i) {
    const double t = n > 1 ? double(i) / double(n - 1) : 0.0;
    d(i) = scale * std::pow(cond, -t);
  }
  std::shuffle(d.data(), d.data() + n, g);
  for (int i = 0; i < std::min(rank_deficit, n); ++i) d(i) = 0.0;
  MatrixXd H = d.asDiagonal();
  for (int k = 0; k < 4 && n > 1; ++k) {
    // H <- P H P with P = I - 2 v v', |v| = 1.
    VectorXd v(n);
    for (int i = 0; i < n; ++i) v(i) = normal(g);
    v.normalize();
    const VectorXd hv = H * v;
    const double vhv = v.dot(hv);
    H -= 2.0 * (v * hv.transpose() + hv * v.transpose());
    H += 4.0 * vhv * (v * v.transpose());
  }
  return 0.5 * (H + H.transpose());
}

/// Options of random_known_qp.
struct KnownQpOptions {
  int n = 10;
  int m = 10;
  double cond = 1.0;     ///< condition number of H (PD part)
  double hscale = 1.0;   ///< largest eigenvalue of H
  int rank_deficit = 0;  ///< zero eigenvalues of H
  double p_equality = 0.1;
  double p_active = 0.4;       ///< of the inequalities / bounds
  double p_degenerate = 0.3;   ///< active with a zero multiplier
  double p_duplicate = 0.1;    ///< a row copied from an earlier one
  double p_combination = 0.1;  ///< a row that is a combination of two earlier ones
  double p_box_row = 0.2;      ///< a row with one nonzero
  double p_tight = 0.05;       ///< an inactive constraint a hair away from x*
  double p_fixed = 0.05;       ///< lb = ub for a variable
  double p_free = 0.2;         ///< a variable without bounds
  /// Of the dense rows: only a prefix of the variables plus the last one (a condensed MPC row of
  /// one stage with its slack), so that A has long zero runs (the solver's packed A x).
  double p_staircase = 0.0;
};

/// A QP with a known optimal point x_star (unique when H is positive definite) and value f_star.
struct KnownQp {
  pathmpc::QpProblem<double> qp;
  VectorXd x_star;
  double f_star = 0.0;
};

/// Builds a random QP from chosen KKT conditions: x*, an active set with multipliers of the right
/// sign (some zero: degenerate), equality rows, duplicated and linearly dependent rows, tight and
/// zero-width bounds; g is then -(H x* + A' y + z).
inline KnownQp random_known_qp(std::mt19937_64& g, const KnownQpOptions& o) {
  const int n = o.n, m = o.m;
  const double inf = std::numeric_limits<double>::infinity();
  KnownQp k;
  pathmpc::QpProblem<double>& qp = k.qp;
  qp.resize(n, m);
  qp.H = random_hessian(g, n, o.cond, o.hscale, o.rank_deficit);
  k.x_star.resize(n);
  for (int j = 0; j < n; ++j) k.x_star(j) = normal(g);
  VectorXd y = VectorXd::Zero(m), z = VectorXd::Zero(n);
  auto gap = [&]() { return coin(g, o.p_tight) ? 1e-6 : uniform(g, 0.05, 2.0); };
  auto multiplier = [&](double sign) {
    return coin(g, o.p_degenerate) ? 0.0 : sign * uniform(g, 0.01, 3.0);
  };
  for (int i = 0; i < m; ++i) {
    const double u = uniform(g, 0.0, 1.0);
    if (i >= 1 && u < o.p_duplicate) {
      qp.A.row(i) = qp.A.row(uniform_int(g, 0, i - 1));
    } else if (i >= 2 && u < o.p_duplicate + o.p_combination) {
      const int a = uniform_int(g, 0, i - 1), b = uniform_int(g, 0, i - 1);
      qp.A.row(i) = normal(g) * qp.A.row(a) + normal(g) * qp.A.row(b);
    } else if (u < o.p_duplicate + o.p_combination + o.p_box_row) {
      qp.A(i, uniform_int(g, 0, n - 1)) = uniform(g, 0.5, 2.0) * (coin(g, 0.5) ? 1.0 : -1.0);
    } else if (o.p_staircase > 0.0 && coin(g, o.p_staircase)) {
      const int last = uniform_int(g, 0, n - 1);
      for (int j = 0; j <= last; ++j) qp.A(i, j) = normal(g);
      qp.A(i, n - 1) = normal(g);
    } else {
      for (int j = 0; j < n; ++j) qp.A(i, j) = normal(g);
    }
    const double act = qp.A.row(i).dot(k.x_star);
    const double v = uniform(g, 0.0, 1.0);
    if (v < o.p_equality) {
      qp.lbA(i) = qp.ubA(i) = act;
      y(i) = coin(g, o.p_degenerate) ? 0.0 : uniform(g, -3.0, 3.0);
    } else if (v < o.p_equality + o.p_active) {
      if (coin(g, 0.5)) {
        qp.lbA(i) = act;
        qp.ubA(i) = coin(g, 0.5) ? inf : act + gap();
        y(i) = multiplier(-1.0);
      } else {
        qp.ubA(i) = act;
        qp.lbA(i) = coin(g, 0.5) ? -inf : act - gap();
        y(i) = multiplier(1.0);
      }
    } else {
      qp.lbA(i) = coin(g, 0.3) ? -inf : act - gap();
      qp.ubA(i) = coin(g, 0.3) ? inf : act + gap();
    }
  }
  for (int j = 0; j < n; ++j) {
    const double xs = k.x_star(j);
    const double v = uniform(g, 0.0, 1.0);
    if (v < o.p_fixed) {
      qp.lb(j) = qp.ub(j) = xs;
      z(j) = coin(g, o.p_degenerate) ? 0.0 : uniform(g, -3.0, 3.0);
    } else if (v < o.p_fixed + o.p_free) {
      // no bounds
    } else if (v < o.p_fixed + o.p_free + o.p_active) {
      if (coin(g, 0.5)) {
        qp.lb(j) = xs;
        qp.ub(j) = coin(g, 0.3) ? inf : xs + gap();
        z(j) = multiplier(-1.0);
      } else {
        qp.ub(j) = xs;
        qp.lb(j) = coin(g, 0.3) ? -inf : xs - gap();
        z(j) = multiplier(1.0);
      }
    } else {
      qp.lb(j) = coin(g, 0.2) ? -inf : xs - gap();
      qp.ub(j) = coin(g, 0.2) ? inf : xs + gap();
    }
  }
  qp.g = -(qp.H * k.x_star + qp.A.transpose() * y + z);
  qp.objective_constant = normal(g);
  k.f_star = 0.5 * k.x_star.dot(qp.H * k.x_star) + qp.g.dot(k.x_star) + qp.objective_constant;
  return k;
}

/// KKT errors of (x, y_rows, y_bounds) for qp, computed in long double from the data alone
/// (convention H x + g + A' y_rows + y_bounds = 0, y <= 0 at a lower bound, >= 0 at an upper).
/// All measures are relative (dimensionless).
struct KktErrors {
  double primal = 0.0;            ///< max violation / (1 + |bound|)
  double stationarity = 0.0;      ///< max |H x + g + A'y + z| / (1 + max magnitude of its terms)
  double sign = 0.0;              ///< max |multiplier| of a side without a bound / (1 + |y|_inf)
  double complementarity = 0.0;   ///< max |mult| * distance to its bound, relative
  double primal_abs = 0.0;        ///< max absolute violation
  double stationarity_abs = 0.0;  ///< max |H x + g + A'y + z|
  double magnitude = 0.0;         ///< max |term| in A x and in the stationarity sums
  std::string where;              ///< the worst entry (for messages)
  double worst() const { return std::max({primal, stationarity, sign, complementarity}); }
};

template <typename Scalar>
KktErrors kkt_errors(const pathmpc::QpProblem<Scalar>& qp,
                     const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& x,
                     const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& y_rows,
                     const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& y_bounds) {
  using LD = long double;
  const int n = static_cast<int>(qp.g.size()), m = static_cast<int>(qp.A.rows());
  KktErrors e;
  LD ymax = 0;
  for (int i = 0; i < m; ++i) ymax = std::max(ymax, std::abs(LD(y_rows(i))));
  for (int j = 0; j < n; ++j) ymax = std::max(ymax, std::abs(LD(y_bounds(j))));
  auto check_side = [&](const char* what, int idx, LD val, LD lo, LD up, LD mult) {
    const LD viol = std::max(LD(lo) - val, val - LD(up));
    e.primal_abs = std::max(e.primal_abs, double(viol));
    if (viol > 0) {
      const double r = double(viol / (1 + std::min(std::abs(lo), std::abs(up))));
      if (r > e.primal) e.primal = r, e.where = std::string(what) + " " + std::to_string(idx);
    }
    const LD scale = 1 + ymax;
    if (mult > 0) {
      if (!std::isfinite(double(up))) {
        e.sign = std::max(e.sign, double(mult / scale));
      } else {
        const double c = double(mult * std::abs(up - val) / (scale * (1 + std::abs(up))));
        e.complementarity = std::max(e.complementarity, c);
      }
    } else if (mult < 0) {
      if (!std::isfinite(double(lo))) {
        e.sign = std::max(e.sign, double(-mult / scale));
      } else {
        const double c = double(-mult * std::abs(val - lo) / (scale * (1 + std::abs(lo))));
        e.complementarity = std::max(e.complementarity, c);
      }
    }
  };
  for (int i = 0; i < m; ++i) {
    LD v = 0, mag = 0;
    for (int j = 0; j < n; ++j) {
      v += LD(qp.A(i, j)) * LD(x(j));
      mag += std::abs(LD(qp.A(i, j)) * LD(x(j)));
    }
    e.magnitude = std::max(e.magnitude, double(mag));
    check_side("row", i, v, qp.lbA(i), qp.ubA(i), y_rows(i));
  }
  for (int j = 0; j < n; ++j) check_side("bound", j, x(j), qp.lb(j), qp.ub(j), y_bounds(j));
  for (int j = 0; j < n; ++j) {
    LD r = LD(qp.g(j)) + LD(y_bounds(j));
    LD mag = std::abs(LD(qp.g(j))) + std::abs(LD(y_bounds(j)));
    for (int k = 0; k < n; ++k) {
      const LD t = LD(qp.H(j, k)) * LD(x(k));
      r += t;
      mag += std::abs(t);
    }
    for (int i = 0; i < m; ++i) {
      const LD t = LD(qp.A(i, j)) * LD(y_rows(i));
      r += t;
      mag += std::abs(t);
    }
    e.stationarity = std::max(e.stationarity, double(std::abs(r) / (1 + mag)));
    e.stationarity_abs = std::max(e.stationarity_abs, double(std::abs(r)));
    e.magnitude = std::max(e.magnitude, double(mag));
  }
  return e;
}

/// Objective 1/2 x'Hx + g'x + c in long double.
template <typename Scalar>
double objective(const pathmpc::QpProblem<Scalar>& qp,
                 const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& x) {
  using LD = long double;
  const int n = static_cast<int>(qp.g.size());
  LD f = qp.objective_constant;
  for (int i = 0; i < n; ++i) {
    LD hx = 0;
    for (int k = 0; k < n; ++k) hx += LD(qp.H(i, k)) * LD(x(k));
    f += LD(0.5) * LD(x(i)) * hx + LD(qp.g(i)) * LD(x(i));
  }
  return double(f);
}

/// Writes a QP that failed a test to `<name>.qps` in the working directory (pathmpc::write_qps,
/// exact round trip) and returns a line for the failure message that names the file and the
/// command that replays it (benchmarks/qp_solve.cpp). Never throws: a file that cannot be written
/// is reported in the returned line instead.
inline std::string write_failing_qp(const pathmpc::QpProblem<double>& qp, const std::string& name) {
  const std::filesystem::path path = std::filesystem::absolute(name + ".qps");
  try {
    std::ofstream out(path);
    pathmpc::write_qps(out, qp, name);
    out.close();
    if (!out) return "could not write " + path.string();
  } catch (const std::exception& e) {
    return "could not write " + path.string() + ": " + e.what();
  }
  return "failing QP written to " + path.string() + " (replay: qp_solve " + path.string() + ")";
}

/// Converts a QP to another scalar type.
template <typename Scalar, typename From>
pathmpc::QpProblem<Scalar> cast_qp(const pathmpc::QpProblem<From>& q) {
  pathmpc::QpProblem<Scalar> r(q.num_variables(), q.num_constraints());
  r.H = q.H.template cast<Scalar>();
  r.g = q.g.template cast<Scalar>();
  r.A = q.A.template cast<Scalar>();
  r.lbA = q.lbA.template cast<Scalar>();
  r.ubA = q.ubA.template cast<Scalar>();
  r.lb = q.lb.template cast<Scalar>();
  r.ub = q.ub.template cast<Scalar>();
  r.objective_constant = Scalar(q.objective_constant);
  return r;
}

}  // namespace pathmpc_test
