// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/spline.hpp
/// The construction-time numerics behind ReferencePath, always in double precision: planar cubic
/// splines (natural or periodic) through waypoints, Gauss–Legendre arc length, iterative
/// re-knotting to arc length and the quintic Hermite map from arc length to the spline parameter.
/// Nothing here is used at evaluation time except through the coefficients it produces.
/// See docs/formulation.md §3 (no thesis equation: the thesis has no path fitting).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace pathmpc {
namespace detail {

/// Nodes (on [0, 1]) and weights (summing to 1) of the n-point Gauss–Legendre rule, computed once
/// by Newton's method on the Legendre polynomial (no hand-typed constants to get wrong).
template <std::size_t N>
struct GaussLegendre {
  std::array<double, N> node{};
  std::array<double, N> weight{};

  GaussLegendre() {
    const double kPi = 3.14159265358979323846;
    for (std::size_t i = 0; i < N; ++i) {
      // Initial guess for the i-th root of P_N on [-1, 1] (Tricomi), then Newton.
      double x = std::cos(kPi * (static_cast<double>(i) + 0.75) / (static_cast<double>(N) + 0.5));
      double dp = 1.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = x;
        for (std::size_t k = 2; k <= N; ++k) {
          const double kk = static_cast<double>(k);
          const double p2 = ((2.0 * kk - 1.0) * x * p1 - (kk - 1.0) * p0) / kk;
          p0 = p1;
          p1 = p2;
        }
        dp = static_cast<double>(N) * (x * p1 - p0) / (x * x - 1.0);
        const double dx = p1 / dp;
        x -= dx;
        if (std::abs(dx) < 1e-16) break;
      }
      node[i] = 0.5 * (1.0 - x);
      weight[i] = 1.0 / ((1.0 - x * x) * dp * dp);  // = w_i / 2 for the [-1, 1] rule
    }
  }
};

/// The shared 8-point rule.
inline const GaussLegendre<8>& gauss_legendre8() {
  static const GaussLegendre<8> rule;
  return rule;
}

/// One planar cubic piece r(u) = a + b u + c u^2 + d u^3, u in [0, h].
struct CubicPiece {
  double ax, ay, bx, by, cx, cy, dx, dy, h;

  void d1(double u, double& x1, double& y1) const {
    x1 = bx + u * (2.0 * cx + 3.0 * dx * u);
    y1 = by + u * (2.0 * cy + 3.0 * dy * u);
  }
  void d2(double u, double& x2, double& y2) const {
    x2 = 2.0 * cx + 6.0 * dx * u;
    y2 = 2.0 * cy + 6.0 * dy * u;
  }
  double speed(double u) const {
    double x1, y1;
    d1(u, x1, y1);
    return std::hypot(x1, y1);
  }
  /// Arc length of the piece over [0, u_end] (8-point Gauss–Legendre on two halves).
  double arc_length(double u_end) const {
    const auto& gl = gauss_legendre8();
    double sum = 0.0;
    const double half = 0.5 * u_end;
    for (int part = 0; part < 2; ++part) {
      for (std::size_t k = 0; k < gl.node.size(); ++k) {
        sum += gl.weight[k] * speed(half * (static_cast<double>(part) + gl.node[k]));
      }
    }
    return sum * half;
  }
};

/// Solves a tridiagonal system in place (Thomas algorithm; the matrices here are strictly
/// diagonally dominant, so no pivoting is needed). sub[0] and sup[n-1] are unused. rhs has two
/// right-hand sides (x and y) interleaved: rhs[2 i], rhs[2 i + 1].
inline void solve_tridiagonal(const std::vector<double>& sub, std::vector<double> diag,
                              const std::vector<double>& sup, std::vector<double>& rhs) {
  const std::size_t n = diag.size();
  for (std::size_t i = 1; i < n; ++i) {
    const double w = sub[i] / diag[i - 1];
    diag[i] -= w * sup[i - 1];
    rhs[2 * i] -= w * rhs[2 * (i - 1)];
    rhs[2 * i + 1] -= w * rhs[2 * (i - 1) + 1];
  }
  rhs[2 * (n - 1)] /= diag[n - 1];
  rhs[2 * (n - 1) + 1] /= diag[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) {
    rhs[2 * i] = (rhs[2 * i] - sup[i] * rhs[2 * (i + 1)]) / diag[i];
    rhs[2 * i + 1] = (rhs[2 * i + 1] - sup[i] * rhs[2 * (i + 1) + 1]) / diag[i];
  }
}

/// Fits the interpolating C2 cubic spline through the points (px, py) with knot spacings h.
/// Open (natural, zero second derivative at both ends): px.size() == h.size() + 1.
/// Closed (periodic): px.size() == h.size() >= 3, piece i runs from point i to point (i+1) mod n.
/// Returns one piece per knot interval.
inline std::vector<CubicPiece> fit_cubic_spline(const std::vector<double>& px,
                                                const std::vector<double>& py,
                                                const std::vector<double>& h, bool closed) {
  const std::size_t ns = h.size();  // number of pieces
  const std::size_t np = px.size();
  auto P = [&](std::size_t i, int coord) { return coord == 0 ? px[i % np] : py[i % np]; };
  // Second derivatives M (x and y interleaved), one per point (open: M_0 = M_n = 0).
  std::vector<double> M(2 * (closed ? ns : ns + 1), 0.0);
  auto slope = [&](std::size_t i, int coord) { return (P(i + 1, coord) - P(i, coord)) / h[i]; };
  if (!closed) {
    if (ns >= 2) {
      const std::size_t m = ns - 1;  // unknowns M_1 .. M_{n-1}
      std::vector<double> sub(m), diag(m), sup(m), rhs(2 * m);
      for (std::size_t k = 0; k < m; ++k) {
        const std::size_t i = k + 1;
        sub[k] = h[i - 1];
        diag[k] = 2.0 * (h[i - 1] + h[i]);
        sup[k] = h[i];
        for (int c = 0; c < 2; ++c) rhs[2 * k + c] = 6.0 * (slope(i, c) - slope(i - 1, c));
      }
      solve_tridiagonal(sub, diag, sup, rhs);
      for (std::size_t k = 0; k < 2 * m; ++k) M[2 + k] = rhs[k];
    }
  } else {
    // Cyclic tridiagonal system, solved by Sherman–Morrison on top of the Thomas algorithm.
    const std::size_t n = ns;
    std::vector<double> sub(n), diag(n), sup(n), rhs(2 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const double hm = h[(i + n - 1) % n];
      sub[i] = hm;
      diag[i] = 2.0 * (hm + h[i]);
      sup[i] = h[i];
      for (int c = 0; c < 2; ++c) rhs[2 * i + c] = 6.0 * (slope(i, c) - slope((i + n - 1) % n, c));
    }
    const double alpha = sup[n - 1];  // row n-1, column 0
    const double beta = sub[0];       // row 0, column n-1
    const double gamma = -diag[0];
    std::vector<double> diag_mod = diag;
    diag_mod[0] -= gamma;
    diag_mod[n - 1] -= alpha * beta / gamma;
    std::vector<double> z(2 * n, 0.0);  // both "right-hand sides" equal u = (gamma, 0, .., alpha)
    z[0] = z[1] = gamma;
    z[2 * (n - 1)] = z[2 * (n - 1) + 1] = alpha;
    solve_tridiagonal(sub, diag_mod, sup, rhs);
    solve_tridiagonal(sub, diag_mod, sup, z);
    for (int c = 0; c < 2; ++c) {
      const double fact = (rhs[c] + beta * rhs[2 * (n - 1) + c] / gamma) /
                          (1.0 + z[c] + beta * z[2 * (n - 1) + c] / gamma);
      for (std::size_t i = 0; i < n; ++i) rhs[2 * i + c] -= fact * z[2 * i + c];
    }
    M = rhs;
  }
  const std::size_t nm = M.size() / 2;
  std::vector<double> Mx(nm), My(nm);
  for (std::size_t i = 0; i < nm; ++i) {
    Mx[i] = M[2 * i];
    My[i] = M[2 * i + 1];
  }
  std::vector<CubicPiece> pieces(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    const std::size_t j = (i + 1) % nm;  // closed: wraps to 0; open: nm = ns + 1, never wraps
    CubicPiece& q = pieces[i];
    q.h = h[i];
    q.ax = P(i, 0);
    q.ay = P(i, 1);
    q.bx = slope(i, 0) - h[i] * (2.0 * Mx[i] + Mx[j]) / 6.0;
    q.by = slope(i, 1) - h[i] * (2.0 * My[i] + My[j]) / 6.0;
    q.cx = 0.5 * Mx[i];
    q.cy = 0.5 * My[i];
    q.dx = (Mx[j] - Mx[i]) / (6.0 * h[i]);
    q.dy = (My[j] - My[i]) / (6.0 * h[i]);
  }
  return pieces;
}

/// Result of fit_arc_length_spline.
struct ArcLengthFit {
  std::vector<CubicPiece> pieces;
  std::vector<double> length;  ///< true arc length of each piece (quadrature)
  int iterations = 0;          ///< re-knotting iterations done
  double knot_residual = 0.0;  ///< max_i |length_i - h_i| / h_i after the last fit
};

/// Fits the spline with knots at cumulative chord length, then repeatedly re-knots it at the
/// arc length of the previous fit until max_i |L_i - h_i| / h_i <= tol (or max_iter refits).
inline ArcLengthFit fit_arc_length_spline(const std::vector<double>& px,
                                          const std::vector<double>& py, bool closed,
                                          double tol = 1e-14, int max_iter = 100) {
  const std::size_t np = px.size();
  const std::size_t ns = closed ? np : np - 1;
  std::vector<double> h(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    const std::size_t j = (i + 1) % np;
    h[i] = std::hypot(px[j] - px[i], py[j] - py[i]);
  }
  ArcLengthFit fit;
  fit.length.resize(ns);
  for (int it = 1; it <= max_iter; ++it) {
    fit.pieces = fit_cubic_spline(px, py, h, closed);
    double residual = 0.0;
    for (std::size_t i = 0; i < ns; ++i) {
      fit.length[i] = fit.pieces[i].arc_length(h[i]);
      residual = std::max(residual, std::abs(fit.length[i] - h[i]) / h[i]);
    }
    fit.iterations = it;
    fit.knot_residual = residual;
    if (!(residual > tol)) break;  // also stops on NaN (caught by the caller's checks)
    h = fit.length;
  }
  return fit;
}

/// One piece of the map from arc length to spline parameter:
/// u(sigma) = u0 + m[0] t + m[1] t^2 + .. + m[4] t^5 with t = sigma - sigma0.
struct ArcMapPiece {
  double sigma0, u0;
  std::array<double, 5> m;
};

/// The parameter u in [0, q.h] at which the arc length of q from 0 equals sigma in [0, L]
/// (safeguarded Newton on the quadrature arc length).
inline double parameter_at_arc_length(const CubicPiece& q, double L, double sigma) {
  double lo = 0.0, hi = q.h;
  double u = sigma / L * q.h;
  for (int it = 0; it < 60; ++it) {
    const double f = q.arc_length(u) - sigma;
    if (f > 0.0)
      hi = u;
    else
      lo = u;
    double next = u - f / q.speed(u);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const double step = std::abs(next - u);
    u = next;
    if (step <= 1e-15 * q.h) break;
  }
  return u;
}

/// Quintic Hermite pieces u(sigma) mapping arc length sigma in [0, L] to the parameter u in
/// [0, q.h] of the cubic piece q. Each matches u, du/dsigma = 1/|r'| and
/// d2u/dsigma2 = -(r'.r'')/|r'|^4 of the exact inverse at both of its ends (so u(sigma) is C2).
/// The interval is split into 1, 2, 4, .. equal parts until the speed error
/// |u'(sigma) |r'(u(sigma))| - 1| is below tol at 9 points inside every part (or max_parts).
/// Returns the pieces; speed_error receives the largest error seen at the checked points.
inline std::vector<ArcMapPiece> arc_length_map(const CubicPiece& q, double L, double tol,
                                               int max_parts, double& speed_error) {
  auto derivs = [&](double u, double& p, double& c) {
    double x1, y1, x2, y2;
    q.d1(u, x1, y1);
    q.d2(u, x2, y2);
    const double v2 = x1 * x1 + y1 * y1;
    p = 1.0 / std::sqrt(v2);
    c = -(x1 * x2 + y1 * y2) / (v2 * v2);
  };
  std::vector<ArcMapPiece> out;
  for (int parts = 1;; parts *= 2) {
    out.assign(static_cast<std::size_t>(parts), ArcMapPiece{});
    double ua = 0.0, pa, ca;
    derivs(0.0, pa, ca);
    double err = 0.0;
    const double w = L / parts;
    for (int j = 0; j < parts; ++j) {
      const double ub = (j + 1 == parts) ? q.h : parameter_at_arc_length(q, L, w * (j + 1));
      double pb, cb;
      derivs(ub, pb, cb);
      const double A = (ub - ua) - pa * w - 0.5 * ca * w * w;
      const double B = (pb - pa - ca * w) * w;
      const double C = (cb - ca) * w * w;
      const double a3 = 10.0 * A - 4.0 * B + 0.5 * C;
      const double a4 = -15.0 * A + 7.0 * B - C;
      const double a5 = 6.0 * A - 3.0 * B + 0.5 * C;
      ArcMapPiece& m = out[static_cast<std::size_t>(j)];
      m.sigma0 = w * j;
      m.u0 = ua;
      m.m = {pa, 0.5 * ca, a3 / (w * w * w), a4 / (w * w * w * w), a5 / (w * w * w * w * w)};
      for (int k = 1; k <= 9; ++k) {
        const double t = w * k / 10.0;
        const double u =
            m.u0 + t * (m.m[0] + t * (m.m[1] + t * (m.m[2] + t * (m.m[3] + t * m.m[4]))));
        const double du = m.m[0] + t * (2.0 * m.m[1] +
                                        t * (3.0 * m.m[2] + t * (4.0 * m.m[3] + t * 5.0 * m.m[4])));
        err = std::max(err, std::abs(du * q.speed(u) - 1.0));
      }
      ua = ub;
      pa = pb;
      ca = cb;
    }
    speed_error = err;
    if (err <= tol || parts >= max_parts) return out;
  }
}

}  // namespace detail
}  // namespace pathmpc
