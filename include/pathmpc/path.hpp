// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file path.hpp
/// A smooth reference path parameterised by arc length, fitted through waypoints
/// (docs/formulation.md §3; no thesis equation: the thesis's path is the x axis, kappa = 0).
///
/// Curve. The path is an interpolating C2 cubic spline r(u) = (x(u), y(u)) through the waypoints
/// (natural, i.e. zero second derivative, at the ends of an open path; periodic for a closed
/// one), so position, heading and curvature are continuous everywhere and the curvature
/// derivative is piecewise continuous (it may jump at the waypoints). The knots are at arc length:
/// starting from the chord lengths, the spline is refitted with each knot interval set to the
/// Gauss–Legendre arc length of the previous fit until the two agree to 1e-14 (relative).
/// Inside each piece the spline's own parameter u is then close to, but not exactly, arc length;
/// evaluate() therefore maps the arc length s to u with piecewise quintic Hermite polynomials that
/// match the exact inverse u(s) and its first two derivatives at their ends (so u(s) is C2).
/// The result:
///   - |dr/ds| = 1 to about 1e-10 (double): the construction splits each piece's map into 1, 2,
///     4, .. 128 parts until |u'(s) |r'(u)| - 1| <= 1e-11 at 9 points inside every part
///     (arc_length_error() reports the largest value seen); the tests confirm |dr/ds| - 1 below
///     1e-9 by central differences on circles, ellipses, a sinusoid and the TUM race tracks. The
///     arc length of each piece is exact to quadrature precision (8-point Gauss–Legendre on two
///     halves). With Scalar = float the coefficients are rounded to float, which dominates
///     (about 1e-6 relative);
///   - heading = atan2(y', x') and curvature = (x' y'' - y' x'') / |r'|^3 are evaluated exactly
///     for the fitted curve (they do not depend on the parameterisation);
///   - curvature_derivative = (d kappa / du) / |r'|.
/// An open path whose waypoints all lie on one line (up to 16 rounding errors of Scalar in the
/// largest coordinate, and in order) is built as an exact straight line: curvature and its
/// derivative are exactly 0 and the length is exactly the distance between the end points.
/// Construction costs about 1 ms per 200 waypoints (a race track: ~6 ms); evaluate() ~35 ns.
///
/// Open paths beyond their ends: for s < 0 or s > length(), the path continues as the straight
/// line along the end tangent (curvature 0, curvature derivative 0); the MPC horizon may look past
/// the end. (The natural spline has zero curvature at its ends, so curvature stays continuous.)
/// Closed paths wrap s into [0, length()): any real s is valid, including negative s and several
/// laps.
///
/// Conventions: SI units, angles in radians, heading counter-clockwise from the global x axis and
/// wrapped to (-pi, pi], curvature positive when the path turns left.

#include <pathmpc/common.hpp>
#include <pathmpc/detail/spline.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pathmpc {

/// Everything about the path at one arc length.
template <typename Scalar>
struct PathPoint {
  Scalar x{0};                     ///< [m]
  Scalar y{0};                     ///< [m]
  Scalar heading{0};               ///< [rad], wrapped to (-pi, pi]
  Scalar curvature{0};             ///< [1/m], d heading / ds, positive = turning left
  Scalar curvature_derivative{0};  ///< [1/m^2], d curvature / ds
};

/// Position, unit tangent and curvature at one arc length: evaluate() without the atan2 (what a
/// projection needs in its inner loop).
template <typename Scalar>
struct PathFrame {
  Scalar x{0};          ///< [m]
  Scalar y{0};          ///< [m]
  Scalar tx{1};         ///< x component of the unit tangent: cos heading
  Scalar ty{0};         ///< y component of the unit tangent: sin heading
  Scalar curvature{0};  ///< [1/m]
};

/// Thrown by the ReferencePath constructors for bad input. An std::invalid_argument whose message
/// says what is wrong; waypoint() is the index (row of the waypoint matrix) it concerns, or -1.
class InvalidPathError : public std::invalid_argument {
 public:
  /// An error whose what() is `message`, about row `waypoint` of the waypoint matrix (-1: none
  /// in particular).
  InvalidPathError(const std::string& message, Index waypoint)
      : std::invalid_argument(message), waypoint_(waypoint) {}
  /// The row of the waypoint matrix the error concerns, or -1 when it concerns no single one.
  Index waypoint() const { return waypoint_; }

 private:
  Index waypoint_;
};

/// A reference path through waypoints, parameterised by arc length s [m]. Immutable after
/// construction; evaluation is const, allocation-free and thread-safe.
template <typename Scalar>
class ReferencePath {
 public:
  /// The empty path (length 0, no waypoints). Evaluating it is a precondition violation.
  ReferencePath() = default;

  /// Fits the path through waypoints (N x 2 matrix of (x, y) [m], in driving order).
  /// closed = true joins the last waypoint back to the first (periodic spline); a last waypoint
  /// that repeats the first one is accepted and dropped.
  /// @throws InvalidPathError (an std::invalid_argument) when the matrix is not N x 2, has fewer
  ///   than 2 waypoints (closed: fewer than 3 distinct ones), a NaN/Inf entry, two consecutive
  ///   waypoints closer than 1e-9 times the size of the bounding box ("duplicates"), or waypoints
  ///   that turn back on themselves so that the fitted curve has a cusp.
  explicit ReferencePath(const MatrixX<Scalar>& waypoints, bool closed = false) {
    build(waypoints, nullptr, nullptr, closed);
  }

  /// As above, with road half-widths per waypoint [m]: the distances from the centre line to the
  /// right and to the left road edge, in the driving direction. Between waypoints they are
  /// interpolated linearly in s (beyond the ends of an open path: held constant).
  /// @throws InvalidPathError also when a width vector's size differs from the number of
  ///   waypoints or a width is negative or not finite.
  ReferencePath(const MatrixX<Scalar>& waypoints, const VectorX<Scalar>& width_right,
                const VectorX<Scalar>& width_left, bool closed = false) {
    build(waypoints, &width_right, &width_left, closed);
  }

  /// Total arc length [m] (closed: of one lap).
  Scalar length() const { return length_; }
  /// True for a closed path (periodic spline; s wraps modulo length()).
  bool closed() const { return closed_; }
  /// Number of waypoints kept (a dropped closing duplicate is not counted).
  Index num_waypoints() const { return static_cast<Index>(waypoints_.size()); }
  /// Number of spline pieces: num_waypoints() - 1 (open) or num_waypoints() (closed).
  Index num_segments() const { return static_cast<Index>(segments_.size()); }
  /// Waypoint i as kept (a straight path's waypoints are snapped onto its line).
  Vector2<Scalar> waypoint(Index i) const {
    return Vector2<Scalar>(waypoints_[static_cast<std::size_t>(i)].x,
                           waypoints_[static_cast<std::size_t>(i)].y);
  }
  /// Arc length [m] at waypoint i, 0 <= i <= num_segments(); i == num_segments() gives length()
  /// (on a closed path: the first waypoint again, one lap later).
  Scalar waypoint_s(Index i) const { return knots_[static_cast<std::size_t>(i)]; }
  /// Largest |dr/ds| - 1 of the arc-length map found by the construction's own check (9 points
  /// inside each map piece, computed in double): the arc-length tolerance of this path.
  double arc_length_error() const { return arc_length_error_; }

  /// Closed: s wrapped into [0, length()); open: s unchanged.
  Scalar wrap_s(Scalar s) const {
    if (!closed_) return s;
    Scalar w = std::fmod(s, length_);
    if (w < Scalar(0)) w += length_;
    if (w >= length_) w = Scalar(0);  // w + length_ rounded up to length_
    return w;
  }

  /// Index of the spline piece that holds arc length s (after wrapping; clamped to the first or
  /// last piece beyond the ends of an open path). Binary search over the knots.
  Index segment_index(Scalar s) const {
    const Scalar w = wrap_s(s);
    const auto first = knots_.begin() + 1;
    const auto last = knots_.end() - 1;
    const auto it = std::upper_bound(first, last, w);
    return static_cast<Index>(it - knots_.begin()) - 1;
  }

  /// Position, heading, curvature and its derivative at arc length s. No allocation.
  PathPoint<Scalar> evaluate(Scalar s) const {
    Local l;
    local(s, l, true);
    PathPoint<Scalar> p;
    p.x = l.x;
    p.y = l.y;
    p.heading = std::atan2(l.y1, l.x1);
    if (p.heading <= -pi<Scalar>()) p.heading = pi<Scalar>();  // atan2(-0, x < 0) = -pi
    p.curvature = l.kappa;
    p.curvature_derivative = l.dkappa;
    return p;
  }

  /// Position, unit tangent and curvature at arc length s (no atan2, no curvature derivative).
  PathFrame<Scalar> frame(Scalar s) const {
    Local l;
    local(s, l, false);
    PathFrame<Scalar> f;
    f.x = l.x;
    f.y = l.y;
    const Scalar inv = Scalar(1) / std::hypot(l.x1, l.y1);
    f.tx = l.x1 * inv;
    f.ty = l.y1 * inv;
    f.curvature = l.kappa;
    return f;
  }

  /// Position (x, y) [m] at arc length s (beyond the ends of an open path: on the straight
  /// continuation).
  Vector2<Scalar> position(Scalar s) const {
    const PathFrame<Scalar> f = frame(s);
    return Vector2<Scalar>(f.x, f.y);
  }
  /// [rad], wrapped to (-pi, pi].
  Scalar heading(Scalar s) const { return evaluate(s).heading; }
  /// kappa = d heading / ds [1/m], positive = turning left.
  Scalar curvature(Scalar s) const {
    Local l;  // not frame(s): its tangent costs a hypot the controller's per-stage calls need not
    local(s, l, false);
    return l.kappa;
  }
  /// d kappa / ds [1/m^2].
  Scalar curvature_derivative(Scalar s) const { return evaluate(s).curvature_derivative; }

  /// True when the path was built with road widths; without them width_left() and
  /// width_right() return +inf.
  bool has_widths() const { return has_widths_; }
  /// Distance [m] from the centre line to the left road edge at s; +inf without widths.
  Scalar width_left(Scalar s) const {
    return has_widths_ ? interp_width(s, wl_) : infinity<Scalar>();
  }
  /// Distance [m] from the centre line to the right road edge at s; +inf without widths.
  Scalar width_right(Scalar s) const {
    return has_widths_ ? interp_width(s, wr_) : infinity<Scalar>();
  }

  /// Sets a speed limit [m/s] per waypoint (num_waypoints() entries, each > 0; +inf: none), in
  /// force from that waypoint to the next one, like a road sign (beyond the ends of an open path:
  /// the first and the last one). Longitudinal control keeps the plan below it
  /// (docs/formulation.md §17, "Speed profile"); an empty vector removes the limits.
  /// @throws InvalidPathError for a wrong size or a limit that is not > 0 (NaN included).
  void set_speed_limits(const VectorX<Scalar>& limits) {
    if (limits.size() == 0) {
      speed_limits_.clear();
      return;
    }
    if (limits.size() != num_waypoints())
      fail("set_speed_limits: " + std::to_string(limits.size()) + " limits for " +
           std::to_string(num_waypoints()) + " waypoints");
    for (Index i = 0; i < limits.size(); ++i)
      if (!(limits(i) > Scalar(0)))
        fail("set_speed_limits: limit " + std::to_string(double(limits(i))) + " at waypoint " +
                 std::to_string(i) + " must be > 0",
             i);
    speed_limits_.assign(limits.data(), limits.data() + limits.size());
  }
  /// True when set_speed_limits() gave limits.
  bool has_speed_limits() const { return !speed_limits_.empty(); }
  /// The speed limit [m/s] at arc length s: that of the waypoint that starts its piece; +inf
  /// without limits.
  Scalar speed_limit(Scalar s) const {
    if (speed_limits_.empty()) return infinity<Scalar>();
    if (!closed_ && s >= length_) return speed_limits_.back();
    if (!closed_ && s <= Scalar(0)) return speed_limits_.front();
    return speed_limits_[static_cast<std::size_t>(segment_index(s))];
  }

 private:
  struct Point {
    Scalar x, y;
  };
  /// Piece i: r(u) = a + b u + c u^2 + d u^3, u = u(sigma) for sigma = s - knot_i in [0, length],
  /// u(sigma) given by map pieces [map_begin, map_begin + map_count) of equal width.
  struct Segment {
    Scalar ax, ay, bx, by, cx, cy, dx, dy;
    Scalar length;
    Scalar map_scale;  ///< map_count / length
    std::uint32_t map_begin, map_count;
  };
  /// u = u0 + m1 t + .. + m5 t^5, t = sigma - sigma0.
  struct MapPiece {
    Scalar sigma0, u0, m1, m2, m3, m4, m5;
  };
  /// Position and u-derivatives (x1 = dx/du, ...) at one point, plus kappa and d kappa / ds.
  struct Local {
    Scalar x, y, x1, y1, kappa, dkappa;
  };

  void local(Scalar s, Local& l, bool want_dkappa) const {
    Scalar sigma;
    const Segment* g;
    Scalar extra = Scalar(0);  // distance travelled beyond an open path's end, along the tangent
    if (closed_) {
      const Scalar w = wrap_s(s);
      const Index i = segment_index(w);
      g = &segments_[static_cast<std::size_t>(i)];
      sigma = w - knots_[static_cast<std::size_t>(i)];
    } else if (s <= Scalar(0)) {
      g = &segments_.front();
      sigma = Scalar(0);
      extra = s;
    } else if (s >= length_) {
      g = &segments_.back();
      sigma = g->length;
      extra = s - length_;
    } else {
      const Index i = segment_index(s);
      g = &segments_[static_cast<std::size_t>(i)];
      sigma = s - knots_[static_cast<std::size_t>(i)];
    }
    std::uint32_t j = 0;
    if (g->map_count > 1) {
      const Scalar r = sigma * g->map_scale;  // in [0, map_count]; NaN stays in piece 0
      if (r >= Scalar(1)) j = std::min(static_cast<std::uint32_t>(r), g->map_count - 1);
    }
    const MapPiece& m = map_[g->map_begin + j];
    const Scalar t = sigma - m.sigma0;
    const Scalar u = m.u0 + t * (m.m1 + t * (m.m2 + t * (m.m3 + t * (m.m4 + t * m.m5))));
    l.x = g->ax + u * (g->bx + u * (g->cx + u * g->dx));
    l.y = g->ay + u * (g->by + u * (g->cy + u * g->dy));
    l.x1 = g->bx + u * (Scalar(2) * g->cx + Scalar(3) * g->dx * u);
    l.y1 = g->by + u * (Scalar(2) * g->cy + Scalar(3) * g->dy * u);
    if (extra != Scalar(0)) {  // straight continuation beyond an open path's end
      const Scalar inv = Scalar(1) / std::hypot(l.x1, l.y1);
      l.x += extra * l.x1 * inv;
      l.y += extra * l.y1 * inv;
      l.kappa = Scalar(0);
      l.dkappa = Scalar(0);
      return;
    }
    const Scalar x2 = Scalar(2) * g->cx + Scalar(6) * g->dx * u;
    const Scalar y2 = Scalar(2) * g->cy + Scalar(6) * g->dy * u;
    const Scalar v2 = l.x1 * l.x1 + l.y1 * l.y1;
    const Scalar v = std::sqrt(v2);
    const Scalar cross = l.x1 * y2 - l.y1 * x2;
    l.kappa = cross / (v2 * v);
    if (want_dkappa) {
      const Scalar cross3 = Scalar(6) * (l.x1 * g->dy - l.y1 * g->dx);
      const Scalar dot = l.x1 * x2 + l.y1 * y2;
      // d kappa / du = cross' / v^3 - 3 kappa (r'.r'') / v^2, and ds = v du.
      l.dkappa = (cross3 / (v2 * v) - Scalar(3) * l.kappa * dot / v2) / v;
    } else {
      l.dkappa = Scalar(0);
    }
  }

  Scalar interp_width(Scalar s, const std::vector<Scalar>& w) const {
    if (!closed_) {
      if (s <= Scalar(0)) return w.front();
      if (s >= length_) return w.back();
    }
    const Scalar ws = wrap_s(s);
    const std::size_t i = static_cast<std::size_t>(segment_index(ws));
    const Scalar t = std::clamp((ws - knots_[i]) / segments_[i].length, Scalar(0), Scalar(1));
    return w[i] + t * (w[i + 1] - w[i]);
  }

  [[noreturn]] static void fail(const std::string& what, Index waypoint = -1) {
    throw InvalidPathError("pathmpc::ReferencePath: " + what, waypoint);
  }
  static std::string num(double v) {
    std::ostringstream os;
    os.precision(10);
    os << v;
    return os.str();
  }

  // Construction (docs/formulation.md §3): validate, fit the arc-length spline (or the exact
  // straight line), then store the pieces, knots, waypoints and widths.
  void build(const MatrixX<Scalar>& wp, const VectorX<Scalar>* wr, const VectorX<Scalar>* wl,
             bool closed);
  static void check_waypoints(const MatrixX<Scalar>& wp);
  static void check_widths(const VectorX<Scalar>& wr, const VectorX<Scalar>& wl, Index n);
  static Index distinct_waypoints(const MatrixX<Scalar>& wp, bool closed);
  void fit_spline(const std::vector<double>& px, const std::vector<double>& py,
                  std::vector<double>& knots);
  static void check_no_cusp(const detail::CubicPiece& q, std::size_t i, std::size_t num_points);
  void store_piece(const detail::CubicPiece& q, double length, std::size_t i);
  void store_widths(const VectorX<Scalar>& wr, const VectorX<Scalar>& wl, std::size_t num_points);

  /// Open path whose waypoints lie on one line, in order: exact straight pieces. Snaps the
  /// waypoints onto the line (px, py are overwritten) and fills knots; false if not straight.
  bool build_straight(std::vector<double>& px, std::vector<double>& py,
                      std::vector<double>& knots) {
    const std::size_t n = px.size();
    const double ex = px[n - 1] - px[0], ey = py[n - 1] - py[0];
    const double len = std::hypot(ex, ey);
    if (!(len > 0.0)) return false;
    const double ux = ex / len, uy = ey / len;
    // Collinear up to a few rounding errors of Scalar in the coordinates.
    double mag = 0.0;
    for (std::size_t i = 0; i < n; ++i) mag = std::max({mag, std::abs(px[i]), std::abs(py[i])});
    const double line_tol = 16.0 * double(std::numeric_limits<Scalar>::epsilon()) * mag;
    std::vector<double> t(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double rx = px[i] - px[0], ry = py[i] - py[0];
      if (std::abs(rx * uy - ry * ux) > line_tol) return false;
      t[i] = rx * ux + ry * uy;
    }
    t[0] = 0.0;
    t[n - 1] = len;
    for (std::size_t i = 1; i < n; ++i) {
      if (!(t[i] > t[i - 1])) return false;
    }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      Segment& g = segments_[i];
      // Snapped start point; the end point uses the exact last waypoint.
      const double sx = (i == 0) ? px[0] : px[0] + t[i] * ux;
      const double sy = (i == 0) ? py[0] : py[0] + t[i] * uy;
      g.ax = Scalar(sx);
      g.ay = Scalar(sy);
      g.bx = Scalar(ux);
      g.by = Scalar(uy);
      g.cx = g.cy = g.dx = g.dy = Scalar(0);
      g.map_begin = static_cast<std::uint32_t>(map_.size());
      g.map_count = 1;
      g.map_scale = Scalar(0);
      map_.push_back(
          MapPiece{Scalar(0), Scalar(0), Scalar(1), Scalar(0), Scalar(0), Scalar(0), Scalar(0)});
      knots[i + 1] = t[i + 1];
    }
    for (std::size_t i = 1; i + 1 < n; ++i) {
      px[i] = px[0] + t[i] * ux;
      py[i] = py[0] + t[i] * uy;
    }
    return true;
  }

  std::vector<Scalar> knots_;  ///< arc length at each waypoint, num_segments() + 1 entries
  std::vector<Segment> segments_;
  std::vector<MapPiece> map_;
  std::vector<Point> waypoints_;
  std::vector<Scalar> wr_, wl_;       ///< widths at each knot (closed: last = first)
  std::vector<Scalar> speed_limits_;  ///< per waypoint, or empty
  Scalar length_{0};
  bool closed_{false};
  bool has_widths_{false};
  double arc_length_error_{0};
};

// ---- construction ----------------------------------------------------------------------------

template <typename Scalar>
void ReferencePath<Scalar>::build(const MatrixX<Scalar>& wp, const VectorX<Scalar>* wr,
                                  const VectorX<Scalar>* wl, bool closed) {
  check_waypoints(wp);
  if (wr != nullptr) check_widths(*wr, *wl, wp.rows());
  const Index n = distinct_waypoints(wp, closed);
  std::vector<double> px(static_cast<std::size_t>(n)), py(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    px[static_cast<std::size_t>(i)] = double(wp(i, 0));
    py[static_cast<std::size_t>(i)] = double(wp(i, 1));
  }
  closed_ = closed;
  const std::size_t ns = closed ? px.size() : px.size() - 1;
  std::vector<double> knots(ns + 1, 0.0);
  segments_.assign(ns, Segment{});
  map_.clear();
  arc_length_error_ = 0.0;
  if (closed || !build_straight(px, py, knots)) {
    fit_spline(px, py, knots);
  }
  knots_.resize(ns + 1);
  for (std::size_t i = 0; i <= ns; ++i) knots_[i] = Scalar(knots[i]);
  for (std::size_t i = 0; i < ns; ++i) segments_[i].length = Scalar(knots[i + 1] - knots[i]);
  length_ = knots_.back();
  waypoints_.resize(px.size());
  for (std::size_t i = 0; i < px.size(); ++i) waypoints_[i] = Point{Scalar(px[i]), Scalar(py[i])};
  has_widths_ = wr != nullptr;
  if (has_widths_) store_widths(*wr, *wl, px.size());
}

// An N x 2 matrix of at least 2 finite (x, y).
template <typename Scalar>
void ReferencePath<Scalar>::check_waypoints(const MatrixX<Scalar>& wp) {
  if (wp.cols() != 2) {
    fail("waypoints must be an N x 2 matrix of (x, y), got " + std::to_string(wp.rows()) + " x " +
         std::to_string(wp.cols()));
  }
  const Index n = wp.rows();
  if (n < 2) fail("need at least 2 waypoints, got " + std::to_string(n));
  for (Index i = 0; i < n; ++i) {
    if (!std::isfinite(wp(i, 0)) || !std::isfinite(wp(i, 1))) {
      fail("waypoint " + std::to_string(i) + " is not finite: (" + num(double(wp(i, 0))) + ", " +
               num(double(wp(i, 1))) + ")",
           i);
    }
  }
}

// One finite width >= 0 per waypoint on each side.
template <typename Scalar>
void ReferencePath<Scalar>::check_widths(const VectorX<Scalar>& wr, const VectorX<Scalar>& wl,
                                         Index n) {
  const VectorX<Scalar>* ws[2] = {&wr, &wl};
  const char* names[2] = {"width_right", "width_left"};
  for (int k = 0; k < 2; ++k) {
    if (ws[k]->size() != n) {
      fail(std::string(names[k]) + " has " + std::to_string(ws[k]->size()) +
           " entries but there are " + std::to_string(n) + " waypoints");
    }
    for (Index i = 0; i < n; ++i) {
      const Scalar v = (*ws[k])(i);
      if (!std::isfinite(v) || v < Scalar(0)) {
        fail(std::string(names[k]) + "[" + std::to_string(i) + "] = " + num(double(v)) +
                 " must be finite and >= 0",
             i);
      }
    }
  }
}

// The number of waypoints to fit: consecutive duplicates (relative to the size of the waypoint
// cloud) are refused; a closed path's last waypoint is dropped when it repeats the first.
template <typename Scalar>
Index ReferencePath<Scalar>::distinct_waypoints(const MatrixX<Scalar>& wp, bool closed) {
  Index n = wp.rows();
  const double extent = std::hypot(double(wp.col(0).maxCoeff()) - double(wp.col(0).minCoeff()),
                                   double(wp.col(1).maxCoeff()) - double(wp.col(1).minCoeff()));
  const double dup_tol = 1e-9 * extent;
  auto dist = [&](Index i, Index j) {
    return std::hypot(double(wp(j, 0)) - double(wp(i, 0)), double(wp(j, 1)) - double(wp(i, 1)));
  };
  for (Index i = 0; i + 1 < n; ++i) {
    if (!(dist(i, i + 1) > dup_tol)) {
      fail("waypoints " + std::to_string(i) + " and " + std::to_string(i + 1) +
               " are duplicates (distance " + num(dist(i, i + 1)) + " m); remove one",
           i + 1);
    }
  }
  if (closed) {
    if (n >= 2 && !(dist(n - 1, 0) > dup_tol)) --n;  // last repeats first: drop it
    if (n < 3) fail("a closed path needs at least 3 distinct waypoints, got " + std::to_string(n));
  }
  return n;
}

// The arc-length-parametrised cubic spline through the points (docs/formulation.md §3), one
// piece per segment, each with its arc-length map; fills knots.
template <typename Scalar>
void ReferencePath<Scalar>::fit_spline(const std::vector<double>& px, const std::vector<double>& py,
                                       std::vector<double>& knots) {
  const detail::ArcLengthFit fit = detail::fit_arc_length_spline(px, py, closed_);
  if (!(fit.knot_residual <= 1e-9)) {
    fail("arc-length re-knotting did not converge (residual " + num(fit.knot_residual) + " after " +
         std::to_string(fit.iterations) + " fits)");
  }
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    check_no_cusp(fit.pieces[i], i, px.size());
    store_piece(fit.pieces[i], fit.length[i], i);
    knots[i + 1] = knots[i] + fit.length[i];
  }
}

// A cusp (the waypoints turn back on themselves) shows as a near-zero speed |r'(u)|, whose mean
// over the piece is 1 after re-knotting, or as the tangent reversing between two samples 1/32 of
// the piece apart.
template <typename Scalar>
void ReferencePath<Scalar>::check_no_cusp(const detail::CubicPiece& q, std::size_t i,
                                          std::size_t num_points) {
  double vmin = std::numeric_limits<double>::infinity();
  bool reverses = false;
  double px1 = 0, py1 = 0;
  for (int k = 0; k <= 32; ++k) {
    double x1, y1;
    q.d1(q.h * k / 32.0, x1, y1);
    vmin = std::min(vmin, std::hypot(x1, y1));
    if (k > 0 && !(x1 * px1 + y1 * py1 > 0.0)) reverses = true;
    px1 = x1;
    py1 = y1;
  }
  if (!(vmin > 0.05) || reverses) {
    fail("the fitted curve has a cusp between waypoints " + std::to_string(i) + " and " +
             std::to_string((i + 1) % num_points) + " (the waypoints turn back on themselves)",
         static_cast<Index>(i));
  }
}

// Segment i's coefficients and its piecewise arc-length map (u as a function of s).
template <typename Scalar>
void ReferencePath<Scalar>::store_piece(const detail::CubicPiece& q, double length, std::size_t i) {
  double err = 0.0;
  const auto pieces = detail::arc_length_map(q, length, 1e-11, 128, err);
  arc_length_error_ = std::max(arc_length_error_, err);
  Segment& g = segments_[i];
  g.map_begin = static_cast<std::uint32_t>(map_.size());
  g.map_count = static_cast<std::uint32_t>(pieces.size());
  g.map_scale = Scalar(double(pieces.size()) / length);
  for (const auto& pc : pieces) {
    map_.push_back(MapPiece{Scalar(pc.sigma0), Scalar(pc.u0), Scalar(pc.m[0]), Scalar(pc.m[1]),
                            Scalar(pc.m[2]), Scalar(pc.m[3]), Scalar(pc.m[4])});
  }
  g.ax = Scalar(q.ax);
  g.ay = Scalar(q.ay);
  g.bx = Scalar(q.bx);
  g.by = Scalar(q.by);
  g.cx = Scalar(q.cx);
  g.cy = Scalar(q.cy);
  g.dx = Scalar(q.dx);
  g.dy = Scalar(q.dy);
}

// The widths at every knot (a closed path's last knot takes the first waypoint's).
template <typename Scalar>
void ReferencePath<Scalar>::store_widths(const VectorX<Scalar>& wr, const VectorX<Scalar>& wl,
                                         std::size_t num_points) {
  const std::size_t ns = segments_.size();
  wr_.resize(ns + 1);
  wl_.resize(ns + 1);
  for (std::size_t i = 0; i <= ns; ++i) {
    const Index j = static_cast<Index>(i % num_points);
    wr_[i] = wr(j);
    wl_[i] = wl(j);
  }
}

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::ReferencePath<double>;
extern template class pathmpc::ReferencePath<float>;
#endif
