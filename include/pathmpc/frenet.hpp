// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file frenet.hpp
/// Road-aligned (Frenet) coordinates relative to a ReferencePath, and the projection of a global
/// pose onto the path (docs/formulation.md §4; thesis Eq. (5b), (9a)-(9c), with the path's
/// X_s(s), Y_s(s), psi_s(s) functions of s).
///
///     X   = X_s(s) - e_y sin(psi_s(s))
///     Y   = Y_s(s) + e_y cos(psi_s(s))
///     psi = psi_s(s) + e_psi
///
/// s [m] is the arc length of the closest path point, e_y [m] the signed lateral offset (positive
/// to the left of the driving direction), e_psi [rad] = wrap(psi - psi_s(s)) in (-pi, pi]. The
/// closest point is unique (and the map smooth) while |e_y| < 1/|kappa| near the foot point and
/// no other part of the path is as close.

#include <pathmpc/common.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/limits.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/settings_table.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace pathmpc {

/// A pose in path coordinates.
template <typename Scalar>
struct FrenetState {
  Scalar s{0};      ///< [m] arc length of the foot point
  Scalar e_y{0};    ///< [m] lateral offset, positive to the left of the path
  Scalar e_psi{0};  ///< [rad] heading error, wrapped to (-pi, pi]
};

/// Outcome of a projection. ok, before_start and beyond_end carry a usable state.
enum class ProjectionStatus {
  ok,                 ///< closest point found, inside the path, within max_distance
  too_far_from_path,  ///< the closest point found is farther than max_distance (or, with
                      ///< global_fallback off, none was found inside the search window)
  before_start,       ///< open path: the pose lies before the start; s < 0 on the start tangent
  beyond_end,         ///< open path: the pose lies beyond the end; s > length on the end tangent
  invalid_input,      ///< the pose (or the guess) has a NaN or Inf; the state is zero
};

/// True when the state can be used: ok, or before_start / beyond_end (on the tangent there).
constexpr bool usable(ProjectionStatus status) {
  return status != ProjectionStatus::too_far_from_path && status != ProjectionStatus::invalid_input;
}

/// The enumerator's name, e.g. "too_far_from_path".
inline const char* to_string(ProjectionStatus status) {
  switch (status) {
    case ProjectionStatus::ok:
      return "ok";
    case ProjectionStatus::too_far_from_path:
      return "too_far_from_path";
    case ProjectionStatus::before_start:
      return "before_start";
    case ProjectionStatus::beyond_end:
      return "beyond_end";
    case ProjectionStatus::invalid_input:
      return "invalid_input";
  }
  return "unknown";
}

/// Settings of FrenetProjector; each field's rule: settings_table().
template <typename Scalar>
struct ProjectionSettings {
  Scalar max_distance{1.0};    ///< [m] farther than this from the path -> too_far_from_path
                               ///< (+inf disables the check)
  Scalar search_window{2.0};   ///< [m] half-width of the local search around the warm start
  int max_iterations{20};      ///< Newton iterations of each refinement
  bool global_fallback{true};  ///< scan the whole path when the local search fails

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using P = ProjectionSettings;
    return make_settings_table(
        "ProjectionSettings",
        setting("max_distance", &P::max_distance, Unit::metre,
                Rule().above(0).note("inf: no check"),
                "farther than this from the path: too_far_from_path"),
        setting("search_window", &P::search_window, Unit::metre, Rule::positive(),
                "the half-width of the local search around the warm start"),
        setting("max_iterations", &P::max_iterations, Unit::none,
                Rule::count(1, double(limits::max_projection_iterations))
                    .from("limits::max_projection_iterations"),
                "Newton iterations of each refinement"),
        setting("global_fallback", &P::global_fallback,
                "scan the whole path when the local search fails"));
  }

  /// @throws std::invalid_argument (SettingError) naming the field and its value when a setting is
  /// out of range.
  void validate() const { validate_fields(*this, settings_table()); }
};

/// Result of FrenetProjector::project.
template <typename Scalar>
struct ProjectionResult {
  /// Outcome. too_far_from_path still fills state and distance for the closest point found;
  /// invalid_input leaves state zero and distance +inf.
  ProjectionStatus status{ProjectionStatus::invalid_input};
  FrenetState<Scalar> state{};          ///< closed path: s in [0, length)
  Scalar distance{infinity<Scalar>()};  ///< [m] from the pose to the closest point of the path
                                        ///< (before_start / beyond_end: to the end point)
  int iterations{0};                    ///< Newton iterations, all refinements together
  bool used_global_search{false};       ///< the whole path was scanned
};

/// The global pose of a Frenet state (docs/formulation.md §4). Beyond the ends of an open path
/// the path's straight continuation is used; closed paths wrap s.
template <typename Scalar>
Pose2<Scalar> frenet_to_pose(const ReferencePath<Scalar>& path, const FrenetState<Scalar>& f) {
  // From the unit tangent (t_x, t_y) = (cos, sin) of the heading: the left normal is (-t_y, t_x),
  // no sine and cosine of the heading (the controller converts every stage of its prediction).
  const PathFrame<Scalar> p = path.frame(f.s);
  Pose2<Scalar> pose;
  pose.x = p.x - f.e_y * p.ty;
  pose.y = p.y + f.e_y * p.tx;
  pose.yaw = wrap_angle(std::atan2(p.ty, p.tx) + f.e_psi);
  return pose;
}

/// Projects global poses onto a path: finds the s that minimises |p - r(s)|.
///
/// Algorithm. Local search in the window [s_guess - search_window, s_guess + search_window]
/// (clamped to [0, length] on an open path): first Newton's method on the root of
/// g(s) = (p - r(s)) . t(s), s += g / (1 - kappa e_y), straight from the guess; it is accepted
/// when it converges without leaving the window (a local minimum of the distance, the one the
/// warm start leads to). Otherwise the window is sampled at 9..65 points and, around the closest
/// sample, the same Newton iteration runs safeguarded by bisection inside the bracket of the
/// neighbouring samples. The local search fails
/// when the closest sample is at a window edge that is not a path end (the minimum may lie
/// outside) or the point found is farther than max_distance; then, if global_fallback is set, the
/// whole path is scanned (4 samples per spline piece, pieces skipped when a bounding circle shows
/// they cannot be closer) and the three best candidates are refined; the closer of the local and
/// the global point wins. A pose equidistant to two far-apart parts of the path therefore keeps
/// the warm-start branch whenever the local search succeeds. Closed paths: the window may cross the
/// seam; s is wrapped into [0, length). Open paths: when the closest point is an end point and the
/// pose lies beyond it (g < 0 at the start, g > 0 at the end), the status is before_start /
/// beyond_end and the state is expressed on the straight continuation (s < 0 or s > length), so
/// frenet_to_pose(result.state) still returns the pose.
///
/// Status precedence: invalid_input, then too_far_from_path (distance > max_distance), then
/// before_start / beyond_end, else ok. The warm start (for project(pose)) is updated by every
/// result with status ok, before_start or beyond_end.
///
/// project() never throws and never allocates. The projector keeps a pointer to the path, which
/// must outlive it (or be replaced by set_path).
template <typename Scalar>
class FrenetProjector {
 public:
  /// @throws std::invalid_argument when settings.validate() does, or the path is empty.
  explicit FrenetProjector(const ReferencePath<Scalar>& path,
                           ProjectionSettings<Scalar> settings = {})
      : settings_(settings) {
    settings_.validate();
    set_path(path);
  }

  /// Projects with the warm start from the last usable result (a global search the first time
  /// and after reset()).
  ProjectionResult<Scalar> project(const Pose2<Scalar>& pose) {
    if (has_warm_start_) return project(pose, warm_s_);
    ProjectionResult<Scalar> r;
    if (!finite_pose(pose)) return invalid();
    Candidate c = global_search(Vector2<Scalar>(pose.x, pose.y), r.iterations);
    r.used_global_search = true;
    finish(pose, c, r);
    return r;
  }

  /// Projects with an explicit warm start s_guess [m] (any real value on a closed path; clamped to
  /// [0, length] on an open one).
  ProjectionResult<Scalar> project(const Pose2<Scalar>& pose, Scalar s_guess) {
    if (!finite_pose(pose) || !std::isfinite(s_guess)) return invalid();
    const Vector2<Scalar> p(pose.x, pose.y);
    ProjectionResult<Scalar> r;
    Candidate c;
    const bool local_ok = local_search(p, s_guess, c, r.iterations, r.used_global_search);
    const bool near = local_ok && !(std::sqrt(c.d2) > settings_.max_distance);
    if (!near && settings_.global_fallback && !r.used_global_search) {
      const Candidate g = global_search(p, r.iterations);
      r.used_global_search = true;
      if (!local_ok || g.d2 < c.d2) c = g;
    } else if (!local_ok) {
      // No global scan allowed and the minimum may lie outside the window: a failure, reported
      // at the closest sample of the window.
      finish(pose, c, r, true);
      return r;
    }
    finish(pose, c, r);
    return r;
  }

  /// Forgets the warm start: the next project(pose) searches the whole path.
  void reset() { has_warm_start_ = false; }

  /// Projects onto another path from now on (it must outlive the projector); resets the warm
  /// start. Allocates (bounding circles of the pieces).
  /// @throws std::invalid_argument when the path is empty.
  void set_path(const ReferencePath<Scalar>& path) {
    if (path.num_segments() < 1) {
      throw std::invalid_argument("pathmpc::FrenetProjector: the path is empty");
    }
    path_ = &path;
    const Index n = path.num_segments();
    circles_.resize(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) {
      const Scalar a = path.waypoint_s(i), b = path.waypoint_s(i + 1);
      Circle& c = circles_[static_cast<std::size_t>(i)];
      c.centre = path.position(Scalar(0.5) * (a + b));
      // |dr/ds| = 1: every point of the piece is within half its length of its middle.
      c.radius = Scalar(0.5) * (b - a) * Scalar(1.001) + Scalar(1e-6);
    }
    reset();
  }

  /// The settings (validated at construction).
  const ProjectionSettings<Scalar>& settings() const { return settings_; }
  /// The path poses are projected onto.
  const ReferencePath<Scalar>& path() const { return *path_; }
  /// The warm start that project(pose) would use; meaningful when has_warm_start().
  Scalar warm_start() const { return warm_s_; }
  /// True once a result with status ok, before_start or beyond_end has set the warm start
  /// (false after construction, reset() and set_path()).
  bool has_warm_start() const { return has_warm_start_; }

 private:
  struct Circle {
    Vector2<Scalar> centre;
    Scalar radius;
  };
  /// A point of the path: s (unwrapped on a closed path), squared distance, and which end of an
  /// open path the pose lies beyond (-1 start, +1 end, 0 none).
  struct Candidate {
    Scalar s{0};
    Scalar d2{infinity<Scalar>()};
    int beyond{0};
  };
  /// g(s) = (p - r(s)) . t(s), its negated derivative 1 - kappa e_y and the squared distance.
  struct Eval {
    Scalar g, denom, d2;
  };

  static bool finite_pose(const Pose2<Scalar>& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
  }
  static ProjectionResult<Scalar> invalid() {
    ProjectionResult<Scalar> r;
    r.status = ProjectionStatus::invalid_input;
    return r;
  }

  Eval eval(const Vector2<Scalar>& p, Scalar s) const {
    const PathFrame<Scalar> f = path_->frame(s);
    const Scalar dx = p.x() - f.x, dy = p.y() - f.y;
    const Scalar e = dy * f.tx - dx * f.ty;
    return Eval{dx * f.tx + dy * f.ty, Scalar(1) - f.curvature * e, dx * dx + dy * dy};
  }
  Scalar d2_at(const Vector2<Scalar>& p, Scalar s) const {
    const Vector2<Scalar> r = path_->position(s);
    return (p - r).squaredNorm();
  }

  /// Where g, of sign `sign` at s_mid, first changes sign on the way to `far`: at `far` itself,
  /// or, when g has the same sign there (the path turns back towards p inside the interval, so g
  /// changes sign twice), at the first of 16 points in between that has the other sign. Returns
  /// {the last point with the sign, the first without}; {s_mid, s_mid} when there is none (the
  /// sample is kept).
  std::pair<Scalar, Scalar> first_sign_change(const Vector2<Scalar>& p, Scalar s_mid, Scalar far,
                                              Scalar sign) const {
    auto flipped = [&](Scalar s) { return sign * eval(p, s).g < Scalar(0); };
    if (flipped(far)) return {s_mid, far};
    constexpr int kScan = 16;
    Scalar inside = s_mid;
    for (int k = 1; k < kScan; ++k) {
      const Scalar sk = s_mid + (far - s_mid) * Scalar(k) / Scalar(kScan);
      if (flipped(sk)) return {inside, sk};
      inside = sk;
    }
    return {s_mid, s_mid};
  }

  /// Minimum of |p - r(s)| near the sample s_mid whose neighbours are lo < s_mid < hi (each
  /// sampled no closer than s_mid). Handles the ends of an open path.
  Candidate refine(const Vector2<Scalar>& p, Scalar lo, Scalar s_mid, Scalar hi,
                   int& iterations) const {
    const Scalar L = path_->length();
    const bool open = !path_->closed();
    Candidate c;
    Eval em = eval(p, s_mid);
    // Open ends: the pose lies beyond the end point when g points out of the path there.
    if (open && s_mid <= Scalar(0) && em.g <= Scalar(0)) {
      c.s = Scalar(0);
      c.d2 = em.d2;
      c.beyond = em.g < Scalar(0) ? -1 : 0;
      return c;
    }
    if (open && s_mid >= L && em.g >= Scalar(0)) {
      c.s = L;
      c.d2 = em.d2;
      c.beyond = em.g > Scalar(0) ? 1 : 0;
      return c;
    }
    // Bracket the root of g (g > 0 before the minimum of the distance, < 0 after it).
    Scalar a = lo, b = hi;
    if (em.g > Scalar(0)) {
      std::tie(a, b) = first_sign_change(p, s_mid, hi, Scalar(1));
    } else if (em.g < Scalar(0)) {
      std::tie(b, a) = first_sign_change(p, s_mid, lo, Scalar(-1));
    } else {
      a = b = s_mid;
    }
    // Newton on g, safeguarded by bisection of [a, b]; stops when the Newton step is below a few
    // rounding errors of s.
    Scalar s = s_mid;
    Eval e = em;
    const Scalar tol =
        Scalar(4) * std::numeric_limits<Scalar>::epsilon() * std::max(Scalar(1), std::abs(s_mid));
    for (int it = 0; it < settings_.max_iterations && b - a > tol && e.g != Scalar(0); ++it) {
      const Scalar newton = e.g / e.denom;
      if (e.denom > Scalar(0) && std::abs(newton) <= tol) break;  // converged
      Scalar next = s + newton;
      if (!(e.denom > Scalar(0)) || !(next > a && next < b)) next = Scalar(0.5) * (a + b);
      const Scalar step = std::abs(next - s);
      s = next;
      e = eval(p, s);
      ++iterations;
      if (e.g > Scalar(0)) {
        a = s;
      } else {
        b = s;
      }
      if (step <= tol) break;
    }
    c.s = s;
    c.d2 = e.d2;
    return c;
  }

  /// The bounded local search around s_guess. False when it failed (minimum at a window edge);
  /// best is then the closest sample. A window that covers a whole closed loop is a global scan.
  bool local_search(const Vector2<Scalar>& p, Scalar s_guess, Candidate& best, int& iterations,
                    bool& used_global) const {
    const Scalar L = path_->length();
    const Scalar W = settings_.search_window;
    Scalar a, b;
    if (path_->closed()) {
      if (Scalar(2) * W >= L) {
        best = global_search(p, iterations);
        used_global = true;
        return true;
      }
      const Scalar g = path_->wrap_s(s_guess);
      a = g - W;
      b = g + W;
    } else {
      const Scalar g = std::clamp(s_guess, Scalar(0), L);
      a = std::max(Scalar(0), g - W);
      b = std::min(L, g + W);
    }
    // Fast path: Newton from the guess, kept inside the window. Warm starts from the previous
    // step of a moving vehicle converge in two or three steps.
    {
      const Scalar g0 = path_->closed() ? path_->wrap_s(s_guess) : std::clamp(s_guess, a, b);
      Scalar s = g0;
      const Scalar tol =
          Scalar(4) * std::numeric_limits<Scalar>::epsilon() * std::max(Scalar(1), std::abs(s));
      for (int it = 0; it < settings_.max_iterations; ++it) {
        const Eval e = eval(p, s);
        if (!(e.denom > Scalar(0.05))) break;  // near a centre of curvature: sample instead
        const Scalar newton = e.g / e.denom;
        if (std::abs(newton) <= tol) {
          best.s = s;
          best.d2 = e.d2;
          best.beyond = 0;
          return true;
        }
        const Scalar next = s + newton;
        if (!(next > a && next < b)) break;  // leaves the window (or an open path's ends)
        s = next;
        ++iterations;
      }
    }
    const Scalar mean_piece = L / Scalar(path_->num_segments());
    const Scalar want = std::ceil((b - a) / (Scalar(0.25) * mean_piece));
    const int n = static_cast<int>(std::clamp(want, Scalar(8), Scalar(64)));
    const Scalar h = (b - a) / Scalar(n);
    int kbest = 0;
    Scalar dbest = infinity<Scalar>();
    for (int k = 0; k <= n; ++k) {
      const Scalar d2 = d2_at(p, k == n ? b : a + h * Scalar(k));
      if (d2 < dbest) {
        dbest = d2;
        kbest = k;
      }
    }
    const bool open = !path_->closed();
    const Scalar sk = kbest == n ? b : a + h * Scalar(kbest);
    if ((kbest == 0 && !(open && a <= Scalar(0))) || (kbest == n && !(open && b >= L))) {
      best.s = sk;
      best.d2 = dbest;
      best.beyond = 0;
      return false;
    }
    best = refine(p, std::max(a, sk - h), sk, std::min(b, sk + h), iterations);
    return true;
  }

  /// Scans every piece of the path; refines the three best candidates.
  Candidate global_search(const Vector2<Scalar>& p, int& iterations) const {
    constexpr int kSub = 4;
    struct Sample {
      Scalar s, d2, h;
    };
    Sample top[3] = {
        {0, infinity<Scalar>(), 0}, {0, infinity<Scalar>(), 0}, {0, infinity<Scalar>(), 0}};
    const Index n = path_->num_segments();
    for (Index i = 0; i < n; ++i) {
      const Circle& c = circles_[static_cast<std::size_t>(i)];
      const Scalar lb = (p - c.centre).norm() - c.radius;
      if (lb > Scalar(0) && lb * lb > top[2].d2) continue;  // cannot beat the third best
      const Scalar a = path_->waypoint_s(i), b = path_->waypoint_s(i + 1);
      const Scalar h = (b - a) / Scalar(kSub);
      Sample sb{a, infinity<Scalar>(), h};
      for (int k = 0; k <= kSub; ++k) {
        const Scalar s = k == kSub ? b : a + h * Scalar(k);
        const Scalar d2 = d2_at(p, s);
        if (d2 < sb.d2) {
          sb.s = s;
          sb.d2 = d2;
        }
      }
      // Keep the three best pieces' samples, sorted.
      if (sb.d2 < top[2].d2) {
        top[2] = sb;
        if (top[2].d2 < top[1].d2) std::swap(top[2], top[1]);
        if (top[1].d2 < top[0].d2) std::swap(top[1], top[0]);
      }
    }
    const Scalar L = path_->length();
    const bool open = !path_->closed();
    Candidate best;
    for (const Sample& t : top) {
      if (!(t.d2 < infinity<Scalar>())) continue;
      Scalar lo = t.s - t.h, hi = t.s + t.h;
      if (open) {
        lo = std::max(lo, Scalar(0));
        hi = std::min(hi, L);
      }
      const Candidate c = refine(p, lo, t.s, hi, iterations);
      if (c.d2 < best.d2) best = c;
    }
    return best;
  }

  /// Turns the chosen candidate into the result and updates the warm start (not when failed).
  void finish(const Pose2<Scalar>& pose, const Candidate& c, ProjectionResult<Scalar>& r,
              bool failed = false) {
    const PathFrame<Scalar> f = path_->frame(c.s);
    const Scalar dx = pose.x - f.x, dy = pose.y - f.y;
    const Scalar heading = std::atan2(f.ty, f.tx);
    const Scalar along = dx * f.tx + dy * f.ty;
    r.state.e_y = dy * f.tx - dx * f.ty;
    r.state.e_psi = wrap_angle(pose.yaw - heading);
    r.distance = std::hypot(dx, dy);
    if (c.beyond != 0) {
      r.state.s = c.s + along;  // on the straight continuation
    } else {
      r.state.s = path_->wrap_s(c.s);
    }
    if (failed || !(r.distance <= settings_.max_distance)) {
      r.status = ProjectionStatus::too_far_from_path;
    } else if (c.beyond < 0) {
      r.status = ProjectionStatus::before_start;
    } else if (c.beyond > 0) {
      r.status = ProjectionStatus::beyond_end;
    } else {
      r.status = ProjectionStatus::ok;
    }
    if (r.status != ProjectionStatus::too_far_from_path) {
      has_warm_start_ = true;
      warm_s_ = path_->closed() ? r.state.s : std::clamp(r.state.s, Scalar(0), path_->length());
    }
  }

  const ReferencePath<Scalar>* path_{nullptr};
  ProjectionSettings<Scalar> settings_;
  std::vector<Circle> circles_;
  Scalar warm_s_{0};
  bool has_warm_start_{false};
};

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::FrenetProjector<double>;
extern template class pathmpc::FrenetProjector<float>;
#endif
