// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file obstacles.hpp
/// Known static obstacles mapped to corridor bounds on e_y (docs/formulation.md §12; thesis §IV
/// and the obstacle rows of Eq. (19)): per stage for a point (update()), or over any arc-length
/// span for points of the body (bounds_over(), what the controller uses), plus the preview offset.
///
/// Each obstacle is an oriented rectangle in global coordinates, inflated by
/// CorridorInflation::obstacle (the safety margin for the body's points; half the vehicle width
/// more for a point standing in for the body), and mapped into the path frame as the box
/// [s_min, s_max] x [ey_min, ey_max] that contains the inflated rectangle: its boundary is sampled
/// densely and every sample is projected onto the path, which is correct on curved paths (not just
/// the centre's projection).
///
/// Side selection generalises the thesis's rule: an obstacle centred left of the path is passed on
/// the right and vice versa; one centred on the path takes the side that minimises the lateral
/// deviation given its neighbours. All obstacles ahead are decided together by a small dynamic
/// programme over {left, right} with the cost
///     sum_i |offset_i| + w_turn |offset_i - offset_{i-1}| + (100 if against the centre rule)
///           + (1e3 if the road leaves no room on that side) + (1e4 if two overlapping obstacles
///           would close the corridor),
/// where offset_i is the e_y the pass needs (ey_max + gap/2 for left, ey_min - gap/2 for right, 0
/// when the obstacle does not cover the path; gap = CorridorInflation::gap_width). A choice is
/// frozen once the obstacle enters the horizon, so it never flips from step to step. Road edges
/// bound the corridor on both sides. A stage whose bounds cross (lb > ub) is "closed": the bounds
/// stay soft in the QP (never infeasible) and the planner reports it.

#include <pathmpc/detail/validate.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/path.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace pathmpc {

/// An oriented rectangle in global coordinates.
template <typename Scalar>
struct Obstacle {
  Scalar x{0};                  ///< centre [m]
  Scalar y{0};                  ///< centre [m]
  Scalar length{Scalar(0.14)};  ///< extent along its heading [m], >= 0
  Scalar width{Scalar(0.14)};   ///< extent across its heading [m], >= 0
  Scalar yaw{0};                ///< heading [rad]

  /// A rectangle centred at (cx, cy) [m], l long along its heading yaw [rad] and w wide across it
  /// [m]: the aggregate {cx, cy, l, w, yaw} under a name that says what the numbers are.
  static Obstacle box(Scalar cx, Scalar cy, Scalar l, Scalar w, Scalar yaw = Scalar(0)) {
    return {cx, cy, l, w, yaw};
  }

  /// A circle of radius r, as the square that contains it (conservative).
  static Obstacle circle(Scalar cx, Scalar cy, Scalar r) {
    return {cx, cy, 2 * r, 2 * r, Scalar(0)};
  }

  /// Throws std::invalid_argument naming the bad field.
  void validate() const {
    using detail::require;
    require(std::isfinite(x), "Obstacle", "x", double(x), "finite");
    require(std::isfinite(y), "Obstacle", "y", double(y), "finite");
    detail::require_non_negative("Obstacle", "length", double(length));
    detail::require_non_negative("Obstacle", "width", double(width));
    require(std::isfinite(yaw), "Obstacle", "yaw", double(yaw), "finite");
  }
};

/// The inflated obstacle in path coordinates.
template <typename Scalar>
struct ObstacleInterval {
  /// [m] smallest arc length of the inflated rectangle's boundary samples (on a closed path it
  /// may be < 0: the interval is s_center plus offsets taken in [-length/2, length/2))
  Scalar s_min{0};
  /// [m] largest arc length of the boundary samples (on a closed path it may be >= length;
  /// s_max - s_min < length there)
  Scalar s_max{0};
  Scalar ey_min{0};      ///< [m] smallest lateral offset of the inflated rectangle, positive left
  Scalar ey_max{0};      ///< [m] largest lateral offset of the inflated rectangle, positive left
  Scalar s_center{0};    ///< [m] projection of the centre
  Scalar ey_center{0};   ///< [m] lateral offset of the centre
  bool relevant{false};  ///< false when the obstacle lies entirely beyond a road edge, or farther
                         ///< than relevance_distance from the path (then only s_center and
                         ///< ey_center are filled, the other bounds are 0)
  /// true when the (relevant) obstacle, together with the relevant obstacles whose intervals
  /// overlap it in s (chained), leaves no gap of CorridorInflation::gap_width across the road
  /// (between the narrowest edges over the group's span and the union of the members' lateral
  /// extents): no way past (docs/formulation.md §17, "Safe stop")
  bool closes_road{false};
  /// Lateral bins of near_face.
  static constexpr int near_face_bins = 32;
  /// [m] the nearest arc length of the inflated rectangle's boundary in each of near_face_bins
  /// equal parts of [ey_min, ey_max] (right to left; +inf in a part the boundary does not reach):
  /// the face met driving along the path in that lane. On a curve a straight face's far ends lie
  /// nearer in arc length than the part ahead of the vehicle (s_min), so a stop before a closure
  /// reads the parts the body covers (CorridorPlanner::gap_to_blockage()). Conservative by
  /// at most the face's change in arc length across one part.
  std::array<Scalar, near_face_bins> near_face{};
};

/// On which side of an obstacle the vehicle passes, relative to the path direction.
enum class PassSide : std::int8_t {
  undecided = 0,  ///< not chosen yet: the obstacle does not bound the corridor
  left = 1,       ///< pass on its left: the corridor's lower bound is raised to ey_max
  right = -1,     ///< pass on its right: the corridor's upper bound is lowered to ey_min
};

/// The enumerator's name: "left", "right" or "undecided".
inline const char* to_string(PassSide s) {
  return s == PassSide::left ? "left" : (s == PassSide::right ? "right" : "undecided");
}

/// The corridor of e_y at one arc length: lower > upper means closed (no room).
template <typename Scalar>
struct CorridorBounds {
  Scalar lower{-infinity<Scalar>()};  ///< [m] smallest allowed e_y
  Scalar upper{infinity<Scalar>()};   ///< [m] largest allowed e_y
};

/// The body's front edge in path coordinates, for a stop before a road closure
/// (CorridorPlanner::gap_to_blockage()): its two corners' reach along the path ahead of the rear
/// axle's s_0 and their lateral offsets, and how far the lane it drives in is widened beyond them
/// on each side. On a curve the edge is tilted in these coordinates (the inner corner reaches
/// furthest).
template <typename Scalar>
struct FrontEdge {
  Scalar right_reach{0};  ///< [m] the front right corner's arc length less s_0
  Scalar right_e_y{0};    ///< [m] its lateral offset, positive left
  Scalar left_reach{0};   ///< [m] the front left corner's arc length less s_0
  Scalar left_e_y{0};     ///< [m] its lateral offset
  Scalar widening{0};     ///< [m] the lane's extent beyond each corner, >= 0

  /// [m] the edge's reach at lateral offset e_y: linear between the corners, the nearer corner's
  /// beyond them.
  Scalar reach_at(Scalar e_y) const {
    const Scalar span = left_e_y - right_e_y;
    if (!(std::abs(span) > 0)) return std::max(left_reach, right_reach);
    const Scalar t = std::clamp((e_y - right_e_y) / span, Scalar(0), Scalar(1));
    return right_reach + t * (left_reach - right_reach);
  }
  /// [m] the lane's lower and upper lateral offsets.
  Scalar lane_low() const { return std::min(left_e_y, right_e_y) - widening; }
  Scalar lane_high() const { return std::max(left_e_y, right_e_y) + widening; }  ///< see lane_low()
};

/// How far the corridor planner grows obstacles and shrinks the road, and how wide a gap the
/// side selection must leave. Not a tuning setting: MpcController derives it from
/// ControllerSettings::safety_margin and the vehicle width. A corridor for a point (the thesis's
/// rear-axle constraint) grows obstacles by half the width plus the margin and shrinks the road by
/// half the width, with gap_width 0; a corridor for points of the body (what the controller uses,
/// docs/formulation.md §12, "Body constraints") grows obstacles by the margin only, keeps the road
/// edges and needs gap_width = the vehicle's width.
template <typename Scalar>
struct CorridorInflation {
  Scalar obstacle{Scalar(0.1)};   ///< [m] what obstacles grow by on every side, >= 0
  Scalar road_edge{Scalar(0.1)};  ///< [m] what road edges are shrunk by, >= 0
  Scalar gap_width{Scalar(0)};    ///< [m] width the vehicle needs between two bounds, >= 0

  /// @throws std::invalid_argument naming the first field that is out of range and its value.
  void validate() const {
    detail::require_non_negative("CorridorInflation", "obstacle", double(obstacle));
    detail::require_non_negative("CorridorInflation", "road_edge", double(road_edge));
    detail::require_non_negative("CorridorInflation", "gap_width", double(gap_width));
  }
};

/// Settings of the corridor planner (ControllerSettings::corridor; docs/formulation.md §12); each
/// field's rule: settings_table().
template <typename Scalar>
struct CorridorSettings {
  /// [m] distance from the centre line to the left road edge (+inf: none); with path widths in
  /// use the smaller of the two applies
  Scalar road_left{infinity<Scalar>()};
  /// [m] distance from the centre line to the right road edge, as road_left
  Scalar road_right{infinity<Scalar>()};
  bool use_path_widths{true};  ///< take the edges from the path's widths when it has them
  Scalar center_tolerance{Scalar(1e-3)};  ///< |ey_center| below this counts as "on the path" [m]
  Scalar turn_weight{Scalar(1)};          ///< w_turn of the side-selection cost
  Scalar relevance_distance{Scalar(5)};   ///< obstacles farther from the path are ignored [m]
  /// samples per rectangle edge (at most limits::max_boundary_samples); set_obstacles() projects
  /// 4 x boundary_samples points per obstacle onto the path
  Index boundary_samples{8};
  Scalar match_tolerance{Scalar(0.05)};  ///< [m] an obstacle re-sent within this keeps its side
  /// [m] how far beyond the body's front the controller previews obstacles: a stage's e_y
  /// reference becomes the offset nearest the path that passes those obstacles on their sides
  /// (formulation §12, "Preview"), so that the plan does not steer back to the path just before
  /// an obstacle the horizon cannot see yet; 0 turns the preview off
  Scalar preview_distance{Scalar(1)};
  /// [m] how far inside its side's bound the preview offset lies: a reference exactly at the
  /// bound leaves the QP degenerate (its unconstrained optimum on the constraint), so that the
  /// active set changes at every step (over the thesis scenario 1636 working-set changes, 160 with
  /// 0.02)
  Scalar preview_clearance{Scalar(0.02)};

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using C = CorridorSettings;
    return make_settings_table(
        "CorridorSettings",
        setting("road_left", &C::road_left, Unit::metre, Rule().above(0).note("inf: none"),
                "the centre line's distance to the left road edge (with path widths in use, the "
                "smaller of the two)"),
        setting("road_right", &C::road_right, Unit::metre, Rule().above(0).note("inf: none"),
                "the centre line's distance to the right road edge, as road_left"),
        setting("use_path_widths", &C::use_path_widths,
                "take the road edges from the path's widths when it has them"),
        setting("center_tolerance", &C::center_tolerance, Unit::metre, Rule().at_least(0),
                "an obstacle centre within this of the path counts as on it"),
        setting("turn_weight", &C::turn_weight, Unit::none, Rule::non_negative(),
                "w_turn of the side-selection cost"),
        setting("relevance_distance", &C::relevance_distance, Unit::metre, Rule().above(0),
                "obstacles farther from the path are ignored"),
        setting("boundary_samples", &C::boundary_samples, Unit::none,
                Rule::count(1, double(limits::max_boundary_samples))
                    .from("limits::max_boundary_samples"),
                "samples per rectangle edge when an obstacle is mapped to the path frame"),
        setting("match_tolerance", &C::match_tolerance, Unit::metre, Rule().at_least(0),
                "an obstacle re-sent within this keeps its side"),
        setting("preview_distance", &C::preview_distance, Unit::metre,
                Rule::non_negative().note("0: off"),
                "how far beyond the body's front obstacles set the e_y reference (the preview)"),
        setting("preview_clearance", &C::preview_clearance, Unit::metre, Rule::non_negative(),
                "how far inside its side's bound the preview reference lies"));
  }

  /// @throws std::invalid_argument (SettingError) naming the first field that is out of range and
  /// its value.
  void validate() const { validate_fields(*this, settings_table()); }
};

/// Maps obstacles to corridor bounds over the horizon; keeps the side choices between steps
/// (docs/formulation.md §12).
template <typename Scalar>
class CorridorPlanner {
 public:
  /// Keeps a pointer to the path: it must outlive the planner. Reserves room for max_obstacles.
  /// @throws std::invalid_argument when settings.validate() or inflation.validate() does, or the
  ///   path is empty.
  CorridorPlanner(const ReferencePath<Scalar>& path, const CorridorSettings<Scalar>& settings,
                  const CorridorInflation<Scalar>& inflation = {}, Index max_obstacles = 64)
      : path_(&path),
        settings_(settings),
        inflation_(inflation),
        projector_(path, projection_settings()) {
    settings_.validate();
    inflation_.validate();
    outline_.resize(std::size_t(4 * settings_.boundary_samples));
    reserve(max_obstacles);
  }

  /// Reserves storage for max_obstacles obstacles (a negative count counts as 0), so that
  /// set_obstacles() and update() do not allocate up to that many.
  void reserve(Index max_obstacles) {
    const auto n = static_cast<std::size_t>(std::max<Index>(max_obstacles, 0));
    obstacles_.reserve(n);
    previous_.reserve(n);
    previous_sides_.reserve(n);
    previous_frozen_.reserve(n);
    intervals_.reserve(n);
    sides_.reserve(n);
    frozen_.reserve(n);
    order_.reserve(n);
    ahead_.reserve(n);
    dp_cost_.reserve(2 * n);
    dp_from_.reserve(2 * n);
  }

  /// Replaces the obstacle set (between steps; allocation-free up to the reserved count, and
  /// beyond it this call grows every buffer, so that update() never allocates). An
  /// obstacle that matches one of the previous set (centre and size within
  /// CorridorSettings::match_tolerance) keeps its side choice, so a perception loop that calls
  /// this every sample does not undo the hysteresis; new obstacles start undecided.
  /// @throws std::invalid_argument for a bad obstacle.
  void set_obstacles(const std::vector<Obstacle<Scalar>>& obstacles) {
    for (const auto& o : obstacles) o.validate();
    // More obstacles than reserved: grow here (configuration time), never in update().
    reserve(std::max(Index(obstacles.size()), Index(obstacles_.capacity())));
    previous_.swap(obstacles_);
    previous_sides_.swap(sides_);
    previous_frozen_.swap(frozen_);
    obstacles_ = obstacles;
    intervals_.resize(obstacles.size());
    for (std::size_t i = 0; i < obstacles.size(); ++i) intervals_[i] = map_to_path(obstacles[i]);
    order_.clear();
    for (std::size_t i = 0; i < obstacles.size(); ++i)
      if (intervals_[i].relevant) order_.push_back(static_cast<Index>(i));
    std::sort(order_.begin(), order_.end(), [&](Index a, Index b) {
      return intervals_[std::size_t(a)].s_min < intervals_[std::size_t(b)].s_min;
    });
    mark_closures();
    reset_sides();
    const Scalar tol = settings_.match_tolerance;
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      for (std::size_t j = 0; j < previous_.size(); ++j) {
        const Obstacle<Scalar>& a = obstacles_[i];
        const Obstacle<Scalar>& b = previous_[j];
        if (std::abs(a.x - b.x) <= tol && std::abs(a.y - b.y) <= tol &&
            std::abs(a.length - b.length) <= tol && std::abs(a.width - b.width) <= tol) {
          sides_[i] = previous_sides_[j];
          frozen_[i] = previous_frozen_[j];
          break;
        }
      }
    }
  }

  /// Switches to another path (which must outlive the planner) and re-maps the obstacles onto
  /// it; side choices are forgotten. Between steps only (the projector re-sizes its search data).
  /// @throws std::invalid_argument when the path is empty.
  void set_path(const ReferencePath<Scalar>& path) {
    if (!(path.length() > Scalar(0)))
      throw std::invalid_argument("CorridorPlanner::set_path: the path is empty");
    path_ = &path;
    projector_.set_path(path);
    const std::vector<Obstacle<Scalar>> obstacles = obstacles_;
    obstacles_.clear();
    set_obstacles(obstacles);
    reset_sides();
  }

  /// Forgets the side choices (e.g. when the vehicle is reset onto another part of the path).
  void reset_sides() {
    sides_.assign(obstacles_.size(), PassSide::undecided);
    frozen_.assign(obstacles_.size(), 0);
  }

  /// Pins the side of obstacle i (e.g. from a higher-level planner); it is then never re-decided.
  /// @throws std::out_of_range when i is not an index into obstacles().
  void set_side(Index i, PassSide side) {
    sides_.at(std::size_t(i)) = side;
    frozen_.at(std::size_t(i)) = side != PassSide::undecided ? 1 : 0;
  }

  /// The obstacles of the last set_obstacles().
  const std::vector<Obstacle<Scalar>>& obstacles() const { return obstacles_; }
  /// Their intervals in path coordinates, one per obstacle in the same order (irrelevant ones
  /// included, with relevant = false).
  const std::vector<ObstacleInterval<Scalar>>& intervals() const { return intervals_; }
  /// The current side choice for obstacle i: undecided until decide_sides() decides it (relevant
  /// obstacles ahead only) or set_side() pins it, or kept from a matching previous obstacle.
  /// @pre 0 <= i < obstacles().size() (not checked, unlike set_side()).
  PassSide side(Index i) const { return sides_[std::size_t(i)]; }
  /// The settings (validated at construction).
  const CorridorSettings<Scalar>& settings() const { return settings_; }
  /// How far obstacles are grown and the road edges shrunk.
  const CorridorInflation<Scalar>& inflation() const { return inflation_; }

  /// Decides the sides of the obstacles ahead of s0 within horizon_length; e_y0 is the vehicle's
  /// current offset. The controller calls it at every step, then takes the body points' bounds
  /// from bounds_over() (update() calls it too, for the corridor at the reference point). A dynamic
  /// programme over the obstacles not yet passed, nearest first; frozen ones keep their side.
  /// Allocation-free after set_obstacles(): the work vectors were reserved for the obstacle count.
  /// docs/formulation.md §12, "Side selection"; generalises the thesis's rule (§IV).
  void decide_sides(Scalar s0, Scalar horizon_length, Scalar e_y0) {
    ahead_.clear();
    for (const Index i : order_) {
      const auto& iv = intervals_[std::size_t(i)];
      if (stop_at_blockages_ && !frozen_[std::size_t(i)] && iv.closes_road) continue;
      if (relative(iv.s_max, s0) >= 0) ahead_.push_back(i);
    }
    std::sort(ahead_.begin(), ahead_.end(), [&](Index a, Index b) {
      return relative(intervals_[std::size_t(a)].s_min, s0) <
             relative(intervals_[std::size_t(b)].s_min, s0);
    });
    const std::size_t count = ahead_.size();
    if (count == 0) return;
    dp_cost_.assign(2 * count, infinity<Scalar>());
    dp_from_.assign(2 * count, -1);
    for (std::size_t j = 0; j < count; ++j) {
      const std::size_t i = std::size_t(ahead_[j]);
      const auto& iv = intervals_[i];
      for (int si = 0; si < 2; ++si) {
        const int side = si == 0 ? 1 : -1;  // left first: exact ties resolve to the left
        if (frozen_[i] && int(sides_[i]) != side) continue;
        const Scalar own = side_cost(iv, side);
        if (j == 0) {
          // Where the vehicle is now matters a little (thesis: least lateral deviation).
          dp_cost_[std::size_t(si)] =
              own + settings_.turn_weight * Scalar(0.1) * std::abs(offset(iv, side) - e_y0);
          continue;
        }
        const auto& prev = intervals_[std::size_t(ahead_[j - 1])];
        for (int sp = 0; sp < 2; ++sp) {
          const Scalar base = dp_cost_[2 * (j - 1) + std::size_t(sp)];
          if (!(base < infinity<Scalar>())) continue;
          const Scalar c =
              base + own + pair_cost(prev, sp == 0 ? 1 : -1, iv, side, s0, horizon_length);
          if (c < dp_cost_[2 * j + std::size_t(si)]) {
            dp_cost_[2 * j + std::size_t(si)] = c;
            dp_from_[2 * j + std::size_t(si)] = sp;
          }
        }
      }
    }
    // Backtrack; freeze the obstacles that have entered the horizon.
    int si = dp_cost_[2 * (count - 1)] <= dp_cost_[2 * (count - 1) + 1] ? 0 : 1;
    for (std::size_t j = count; j-- > 0;) {
      const std::size_t i = std::size_t(ahead_[j]);
      sides_[i] = si == 0 ? PassSide::left : PassSide::right;
      if (relative(intervals_[i].s_min, s0) <= horizon_length) frozen_[i] = 1;
      if (j > 0) si = dp_from_[2 * j + std::size_t(si)];
    }
  }

  /// The corridor of the reference point alone (the thesis's obstacle rows; the controller bounds
  /// the body's points instead: decide_sides() and bounds_over()). Fills lower(k), upper(k)
  /// (k = 0..N-1, N = lower.size()) with the corridor of e_y at
  /// s_k = s_0 + (k + 1) ds, deciding the sides of obstacles ahead. e_y0 is the vehicle's current
  /// offset. An obstacle narrows stage k when its interval meets [s_k - ds, s_k + ds], the two
  /// stage intervals next to s_k, so that one lying between two stage points (ds longer than the
  /// obstacle) bounds both and the path between them too. Returns the number of closed stages
  /// (lower > upper). Allocation-free after set_obstacles(). See docs/formulation.md §12,
  /// "Bounds"; the bounds of the obstacle rows of thesis Eq. (19).
  /// @pre upper.size() == lower.size().
  Index update(Scalar s0, Scalar ds, Scalar e_y0, VectorX<Scalar>& lower, VectorX<Scalar>& upper) {
    const Index n = lower.size();
    decide_sides(s0, ds * Scalar(n), e_y0);
    Index closed = 0;
    for (Index k = 0; k < n; ++k) {
      const CorridorBounds<Scalar> b = bounds_at(s0 + Scalar(k + 1) * ds, ds);
      lower(k) = b.lower;
      upper(k) = b.upper;
      if (b.lower > b.upper) ++closed;
    }
    return closed;
  }

  /// The corridor of e_y at arc length s with the sides decided so far (it decides none): the
  /// road edges there, narrowed by every obstacle with a side whose interval meets
  /// [s - reach, s + reach] (reach >= 0; update() uses ds). Allocation-free; for bounds at points
  /// other than the stage points (e.g. where a body corner is).
  CorridorBounds<Scalar> bounds_at(Scalar s, Scalar reach) const {
    return narrowed({-edge_right(s), edge_left(s)}, s - reach, s + reach);
  }

  /// The corridor over the arc lengths [s_from, s_to] (s_from <= s_to) with the sides decided so
  /// far: the narrowest road there (the edges at both ends and the middle: the path's widths are
  /// linear between waypoints, so this is exact while at most one waypoint lies inside) and every
  /// obstacle with a side whose interval meets the span. For a body that covers the span
  /// (docs/formulation.md §12, "Body constraints"). Allocation-free.
  CorridorBounds<Scalar> bounds_over(Scalar s_from, Scalar s_to) const {
    return narrowed(road_over(s_from, s_to), s_from, s_to);
  }

  /// The road alone over [s_from, s_to] (what bounds_over() narrows): the narrowest edges at both
  /// ends and the middle. Allocation-free.
  CorridorBounds<Scalar> road_over(Scalar s_from, Scalar s_to) const {
    const Scalar mid = Scalar(0.5) * (s_from + s_to);
    const Scalar left = std::min({edge_left(s_from), edge_left(mid), edge_left(s_to)});
    const Scalar right = std::min({edge_right(s_from), edge_right(mid), edge_right(s_to)});
    return {-right, left};
  }

  /// Arc length [m] from s0 forward to the start (s_min) of the nearest obstacle with a side
  /// whose interval meets [s_from, s_to]; 0 when s0 lies inside such an interval, +inf when
  /// none meets the span. Where a plan that meets it must stop instead. Allocation-free.
  Scalar distance_to_bounding(Scalar s0, Scalar s_from, Scalar s_to) const {
    Scalar nearest = infinity<Scalar>();
    for (const Index i : order_) {
      const auto& iv = intervals_[std::size_t(i)];
      if (sides_[std::size_t(i)] == PassSide::undecided || !meets(iv, s_from, s_to)) continue;
      nearest = std::min(nearest, forward_distance(iv, s0));
    }
    return nearest;
  }

  /// Distance [m] from the centre line to the left edge of the corridor at arc length s from the
  /// road alone (road_left, or the path's width_left(s) when smaller and in use, minus
  /// CorridorInflation::road_edge): the road-only corridor is [-edge_right(s), edge_left(s)].
  Scalar edge_left(Scalar s) const {
    Scalar w = settings_.road_left;
    if (settings_.use_path_widths && path_->has_widths()) w = std::min(w, path_->width_left(s));
    return w - inflation_.road_edge;
  }
  /// Distance [m] from the centre line to the right edge of the corridor at arc length s from the
  /// road alone (road_right, or the path's width_right(s) when smaller and in use, minus
  /// CorridorInflation::road_edge); see edge_left().
  Scalar edge_right(Scalar s) const {
    Scalar w = settings_.road_right;
    if (settings_.use_path_widths && path_->has_widths()) w = std::min(w, path_->width_right(s));
    return w - inflation_.road_edge;
  }

  /// The lateral offset nearest the path at which a body gap_width wide (its centre line) passes
  /// every decided obstacle ahead on its side with CorridorSettings::preview_clearance to spare,
  /// for a body covering [s_from, s_to] that previews `preview` metres beyond its front
  /// (docs/formulation.md §12, "Preview"). An obstacle meeting [s_from, s_to] counts fully; one
  /// starting in (s_to, s_to + preview] by the fraction of the preview it has entered, falling
  /// linearly to 0 at s_to + preview, so that the offset changes continuously as the body advances.
  /// 0 when no obstacle is in the way; when obstacles on both sides pull apart (no single offset
  /// passes both), `fallback`. Allocation-free.
  Scalar preview_offset(Scalar s_from, Scalar s_to, Scalar preview, Scalar fallback) const {
    const Scalar half = Scalar(0.5) * inflation_.gap_width + settings_.preview_clearance;
    Scalar lo = 0, hi = 0;  // the offsets the left passes need (>= 0), the right passes (<= 0)
    for (const Index i : order_) {
      const auto& iv = intervals_[std::size_t(i)];
      const PassSide side = sides_[std::size_t(i)];
      if (side == PassSide::undecided || !meets(iv, s_from, s_to + preview)) continue;
      const Scalar into = s_to - (s_from + relative(iv.s_min, s_from));  // < 0: in the preview
      const Scalar weight =
          into >= 0 || !(preview > 0) ? Scalar(1) : std::max(Scalar(0), Scalar(1) + into / preview);
      if (side == PassSide::left) lo = std::max(lo, weight * (iv.ey_max + half));
      if (side == PassSide::right) hi = std::min(hi, weight * (iv.ey_min - half));
    }
    if (lo > 0 && hi < 0) return fallback;
    return lo > 0 ? lo : hi;
  }

  /// Arc length [m] from s0 to the start (s_min) of the nearest relevant obstacle within
  /// [s0, s0 + reach] that closes the road (ObstacleInterval::closes_road: alone or with the
  /// obstacles beside it, no gap of gap_width across the road). +inf when none does. The
  /// whole outline's start: the controller's stop point takes the body's lane
  /// (gap_to_blockage(), docs/formulation.md §17, "Safe stop"); the stages' own corridors also
  /// find closures the groups miss (obstacles staggered in s). Allocation-free.
  Scalar distance_to_blockage(Scalar s0, Scalar reach) const {
    Scalar nearest = infinity<Scalar>();
    for (const Index i : order_) {
      const auto& iv = intervals_[std::size_t(i)];
      if (!iv.closes_road || !meets(iv, s0, s0 + reach)) continue;
      nearest = std::min(nearest, forward_distance(iv, s0));
    }
    return nearest;
  }

  /// Free distance [m] along the path from the body's front edge `front` (at s0) to the nearest
  /// closing obstacle within [s0, s0 + reach] in the body's lane (front.lane_low() to
  /// lane_high()): for each lateral part of the obstacle (ObstacleInterval::near_face) that the
  /// lane meets, the part's face less the edge's reach there. On a curve a straight closure's far
  /// ends lie nearer in arc length than its part ahead of the body, and the edge is tilted: the
  /// whole outline's nearest start less the edge's largest reach stops short by centimetres.
  /// When no closing obstacle within reach meets the lane, that whole-outline distance; +inf when
  /// none closes the road within reach. Allocation-free.
  Scalar gap_to_blockage(Scalar s0, Scalar reach, const FrontEdge<Scalar>& front) const {
    Scalar gap = infinity<Scalar>(), whole = infinity<Scalar>();
    const Scalar largest = std::max(front.left_reach, front.right_reach);
    for (const Index i : order_) {
      const auto& iv = intervals_[std::size_t(i)];
      if (!iv.closes_road || !meets(iv, s0, s0 + reach)) continue;
      whole = std::min(whole, forward_distance(iv, s0) - largest);
      gap = std::min(gap, lane_gap(iv, s0, front));
    }
    return std::isfinite(gap) ? gap : whole;
  }

  /// [m] the nearest arc length of the interval's near_face over the parts that meet
  /// [ey_low, ey_high]; +inf when none does.
  static Scalar near_face_in(const ObstacleInterval<Scalar>& iv, Scalar ey_low, Scalar ey_high) {
    if (!(ey_high >= iv.ey_min && ey_low <= iv.ey_max)) return infinity<Scalar>();
    const Scalar width = (iv.ey_max - iv.ey_min) / Scalar(ObstacleInterval<Scalar>::near_face_bins);
    const int first = near_face_bin(iv, ey_low, width), last = near_face_bin(iv, ey_high, width);
    Scalar face = infinity<Scalar>();
    for (int k = first; k <= last; ++k) face = std::min(face, iv.near_face[std::size_t(k)]);
    return face;
  }

  /// Arc length [m] from s0 forward to the interval's start: 0 when s0 lies inside it; on a
  /// closed path the start may be more than half a lap ahead.
  Scalar forward_distance(const ObstacleInterval<Scalar>& iv, Scalar s0) const {
    return covers(iv, s0)    ? Scalar(0)
           : path_->closed() ? path_->wrap_s(iv.s_min - s0)
                             : std::max(Scalar(0), iv.s_min - s0);
  }

  /// Arc length [m] from s0 forward to `face`, a point of the interval in [s_min, s_max]: 0 when
  /// s0 lies inside the interval past it.
  Scalar forward_distance(const ObstacleInterval<Scalar>& iv, Scalar face, Scalar s0) const {
    if (!path_->closed()) return std::max(Scalar(0), face - s0);
    if (covers(iv, s0) && path_->wrap_s(s0 - face) <= iv.s_max - face) return Scalar(0);
    return path_->wrap_s(face - s0);
  }

  /// With `stop` true, decide_sides() leaves an obstacle that closes the road
  /// (ObstacleInterval::closes_road)
  /// undecided unless set_side() pinned it: it then bounds no corridor, and a controller with
  /// longitudinal control stops before it (gap_to_blockage()) instead of swerving against
  /// a road edge. Off by default (the lateral-only controller passes on the cheaper side).
  void set_stop_at_blockages(bool stop) { stop_at_blockages_ = stop; }

  /// True when arc length s lies inside the interval (modulo the length of a closed path).
  bool covers(const ObstacleInterval<Scalar>& iv, Scalar s) const {
    if (!path_->closed()) return s >= iv.s_min && s <= iv.s_max;
    const Scalar rel = path_->wrap_s(s - iv.s_min);
    return rel <= iv.s_max - iv.s_min;
  }
  /// True when the interval meets [s_from, s_to] (s_from <= s_to; modulo the length of a closed
  /// path): one of them contains the other's start.
  bool meets(const ObstacleInterval<Scalar>& iv, Scalar s_from, Scalar s_to) const {
    if (!path_->closed()) return s_to >= iv.s_min && s_from <= iv.s_max;
    return covers(iv, s_from) || path_->wrap_s(iv.s_min - s_from) <= s_to - s_from;
  }

 private:
  static ProjectionSettings<Scalar> projection_settings() {
    ProjectionSettings<Scalar> p;
    p.max_distance = infinity<Scalar>();
    return p;
  }

  // Samples the inflated rectangle's boundary and projects every sample onto the path
  // (docs/formulation.md §12, "Mapping").
  ObstacleInterval<Scalar> map_to_path(const Obstacle<Scalar>& o) {
    ObstacleInterval<Scalar> iv;
    projector_.reset();
    const ProjectionResult<Scalar> centre = projector_.project(Pose2<Scalar>{o.x, o.y, o.yaw});
    iv.s_center = centre.state.s;
    iv.ey_center = centre.state.e_y;
    const Scalar r = inflation_.obstacle;
    const Scalar a = o.length / 2 + r, b = o.width / 2 + r;
    if (!(centre.distance - std::hypot(a, b) <= settings_.relevance_distance)) return iv;
    const Scalar c = std::cos(o.yaw), sn = std::sin(o.yaw);
    Scalar ds_min = infinity<Scalar>(), ds_max = -infinity<Scalar>();
    iv.ey_min = infinity<Scalar>();
    iv.ey_max = -infinity<Scalar>();
    const Index m = settings_.boundary_samples;
    const Scalar corners[5][2] = {{a, b}, {-a, b}, {-a, -b}, {a, -b}, {a, b}};
    for (int e = 0; e < 4; ++e) {
      for (Index j = 0; j < m; ++j) {
        const Scalar t = Scalar(j) / Scalar(m);
        const Scalar lx = corners[e][0] + t * (corners[e + 1][0] - corners[e][0]);
        const Scalar ly = corners[e][1] + t * (corners[e + 1][1] - corners[e][1]);
        const Pose2<Scalar> p{o.x + c * lx - sn * ly, o.y + sn * lx + c * ly, Scalar(0)};
        const ProjectionResult<Scalar> pr = projector_.project(p, iv.s_center);
        Scalar rel = pr.state.s - iv.s_center;
        if (path_->closed()) {
          const Scalar len = path_->length();
          rel = path_->wrap_s(rel + len / 2) - len / 2;
        }
        ds_min = std::min(ds_min, rel);
        ds_max = std::max(ds_max, rel);
        iv.ey_min = std::min(iv.ey_min, pr.state.e_y);
        iv.ey_max = std::max(iv.ey_max, pr.state.e_y);
        outline_[std::size_t(e * m + j)] = {iv.s_center + rel, pr.state.e_y};
      }
    }
    iv.s_min = iv.s_center + ds_min;
    iv.s_max = iv.s_center + ds_max;
    fill_near_face(iv, 4 * m);
    // Off the road entirely: it cannot constrain the corridor.
    const Scalar road_l = edge_left(iv.s_center) + inflation_.road_edge;
    const Scalar road_r = edge_right(iv.s_center) + inflation_.road_edge;
    iv.relevant = (iv.ey_min < road_l) && (iv.ey_max > -road_r);
    return iv;
  }

  // gap_to_blockage() for one interval: per lateral part that the lane meets, the part's face
  // less the edge's largest reach over the part's share of the lane (the reach is linear in
  // e_y: the largest at an end); +inf when the lane misses the interval.
  Scalar lane_gap(const ObstacleInterval<Scalar>& iv, Scalar s0,
                  const FrontEdge<Scalar>& front) const {
    const Scalar low = std::max(front.lane_low(), iv.ey_min);
    const Scalar high = std::min(front.lane_high(), iv.ey_max);
    if (!(low <= high)) return infinity<Scalar>();
    const Scalar width = (iv.ey_max - iv.ey_min) / Scalar(ObstacleInterval<Scalar>::near_face_bins);
    Scalar gap = infinity<Scalar>();
    for (int k = near_face_bin(iv, low, width); k <= near_face_bin(iv, high, width); ++k) {
      const Scalar face = iv.near_face[std::size_t(k)];
      if (!std::isfinite(face)) continue;
      const Scalar from = std::max(low, iv.ey_min + Scalar(k) * width);
      const Scalar to = std::min(high, iv.ey_min + Scalar(k + 1) * width);
      const Scalar edge = std::max(front.reach_at(from), front.reach_at(to));
      gap = std::min(gap, forward_distance(iv, face, s0) - edge);
    }
    return gap;
  }

  // ObstacleInterval::near_face from the first `count` points of outline_ (the boundary samples
  // in order, a closed polygon in (s, e_y)): each of its sides, clipped to each lateral part it
  // crosses, lowers that part's value to the side's smaller arc length there (linear between the
  // samples, which lie boundary_samples to a rectangle's edge).
  void fill_near_face(ObstacleInterval<Scalar>& iv, Index count) const {
    constexpr int bins = ObstacleInterval<Scalar>::near_face_bins;
    iv.near_face.fill(infinity<Scalar>());
    const Scalar width = (iv.ey_max - iv.ey_min) / Scalar(bins);
    for (Index q = 0; q < count; ++q) {
      const auto& a = outline_[std::size_t(q)];
      const auto& b = outline_[std::size_t((q + 1) % count)];
      const int first = near_face_bin(iv, std::min(a[1], b[1]), width);
      const int last = near_face_bin(iv, std::max(a[1], b[1]), width);
      for (int k = first; k <= last; ++k) {
        const Scalar lo = iv.ey_min + Scalar(k) * width, hi = lo + width;
        iv.near_face[std::size_t(k)] = std::min(iv.near_face[std::size_t(k)],
                                                std::min(s_on_side(a, b, lo), s_on_side(a, b, hi)));
      }
    }
  }

  // The lateral part of `iv` (of `width`) that e_y lies in, clamped to the parts.
  static int near_face_bin(const ObstacleInterval<Scalar>& iv, Scalar e_y, Scalar width) {
    constexpr int bins = ObstacleInterval<Scalar>::near_face_bins;
    if (!(width > 0)) return 0;
    const Scalar k = std::floor((e_y - iv.ey_min) / width);
    if (!(k > 0)) return 0;  // NaN included
    return k >= Scalar(bins - 1) ? bins - 1 : int(k);
  }

  // The arc length of the side a-b (points (s, e_y)) at lateral offset e_y clamped to the side's
  // own lateral range: linear between its ends.
  static Scalar s_on_side(const std::array<Scalar, 2>& a, const std::array<Scalar, 2>& b,
                          Scalar e_y) {
    const Scalar span = b[1] - a[1];
    if (!(std::abs(span) > 0)) return std::min(a[0], b[0]);
    const Scalar t = std::clamp((e_y - a[1]) / span, Scalar(0), Scalar(1));
    return a[0] + t * (b[0] - a[0]);
  }

  // ObstacleInterval::closes_road, decided on the obstacles together once they are all mapped
  // (docs/formulation.md §17, "Safe stop"): the relevant obstacles (order_, sorted by s_min)
  // form groups whose intervals overlap in s, chained; a group closes the road when no lateral
  // gap across the road at the group's span (between the narrowest edges and the union of the
  // members' [ey_min, ey_max]) is gap_width wide. Two boxes side by side with a gap narrower than
  // the vehicle then close the road together, which neither does alone: deciding a side for each
  // first would send the vehicle against an edge. Chaining is conservative: two members that do
  // not overlap each other in s may leave a slalom between them; the vehicle then stops.
  void mark_closures() {
    std::size_t first = 0;
    while (first < order_.size()) {
      std::size_t last = first;
      Scalar s_hi = intervals_[std::size_t(order_[first])].s_max;
      while (last + 1 < order_.size() && intervals_[std::size_t(order_[last + 1])].s_min <= s_hi) {
        ++last;
        s_hi = std::max(s_hi, intervals_[std::size_t(order_[last])].s_max);
      }
      const bool closed = group_leaves_no_gap(first, last, s_hi);
      for (std::size_t j = first; j <= last; ++j)
        intervals_[std::size_t(order_[j])].closes_road = closed;
      first = last + 1;
    }
  }

  // True when the members order_[first..last] (spanning up to s_hi) leave no gap of gap_width
  // across the road: the widest free interval between the right edge, the members' lateral
  // extents (sorted by ey_min) and the left edge is narrower. Allocation-free: ahead_ (a per-step
  // work vector, reserved for the obstacle count) holds the members while they are sorted.
  bool group_leaves_no_gap(std::size_t first, std::size_t last, Scalar s_hi) {
    const Scalar s_lo = intervals_[std::size_t(order_[first])].s_min;
    Scalar left = infinity<Scalar>(), right = infinity<Scalar>();
    for (const Scalar s : {s_lo, Scalar(0.5) * (s_lo + s_hi), s_hi}) {
      left = std::min(left, edge_left(s));
      right = std::min(right, edge_right(s));
    }
    ahead_.assign(order_.begin() + std::ptrdiff_t(first),
                  order_.begin() + std::ptrdiff_t(last + 1));
    std::sort(ahead_.begin(), ahead_.end(), [&](Index a, Index b) {
      return intervals_[std::size_t(a)].ey_min < intervals_[std::size_t(b)].ey_min;
    });
    const Scalar gap = inflation_.gap_width;
    Scalar free_from = -right;  // the lowest e_y not yet covered
    for (const Index i : ahead_) {
      const auto& iv = intervals_[std::size_t(i)];
      if (iv.ey_min - free_from >= gap) return false;
      free_from = std::max(free_from, iv.ey_max);
    }
    return !(left - free_from >= gap);
  }

  // b narrowed by every obstacle with a side whose interval meets [s_from, s_to].
  CorridorBounds<Scalar> narrowed(CorridorBounds<Scalar> b, Scalar s_from, Scalar s_to) const {
    for (const Index i : order_) {
      const auto& iv = intervals_[std::size_t(i)];
      if (!meets(iv, s_from, s_to)) continue;
      const PassSide side = sides_[std::size_t(i)];
      if (side == PassSide::right) b.upper = std::min(b.upper, iv.ey_min);
      if (side == PassSide::left) b.lower = std::max(b.lower, iv.ey_max);
    }
    return b;
  }

  // e_y the vehicle's centre line needs to pass on a side: the obstacle's edge plus half the gap
  // width, or 0 when that leaves the path free.
  Scalar offset(const ObstacleInterval<Scalar>& iv, int side) const {
    const Scalar half = Scalar(0.5) * inflation_.gap_width;
    return side == 1 ? std::max(iv.ey_max + half, Scalar(0))
                     : std::min(iv.ey_min - half, Scalar(0));
  }

  Scalar side_cost(const ObstacleInterval<Scalar>& iv, int side) const {
    Scalar c = std::abs(offset(iv, side));
    if (iv.ey_center > settings_.center_tolerance && side == 1) c += Scalar(100);
    if (iv.ey_center < -settings_.center_tolerance && side == -1) c += Scalar(100);
    // No room for the gap width between the obstacle and the road edge on that side.
    const Scalar gap = inflation_.gap_width;
    if (side == 1 && iv.ey_max + gap > edge_left(iv.s_center)) c += Scalar(1000);
    if (side == -1 && iv.ey_min - gap < -edge_right(iv.s_center)) c += Scalar(1000);
    return c;
  }

  // Arc length from s0 to s, in [-length/2, length/2) on a closed path.
  Scalar relative(Scalar s, Scalar s0) const {
    if (!path_->closed()) return s - s0;
    const Scalar half = path_->length() / 2;
    return path_->wrap_s(s - s0 + half) - half;
  }

  Scalar pair_cost(const ObstacleInterval<Scalar>& p, int sp, const ObstacleInterval<Scalar>& q,
                   int sq, Scalar s0, Scalar interaction) const {
    const Scalar gap = relative(q.s_min, s0) - relative(p.s_max, s0);
    Scalar c = settings_.turn_weight * std::abs(offset(q, sq) - offset(p, sp)) *
               (gap < interaction ? Scalar(1) : Scalar(0.1));
    if (gap < 0 && sp != sq) {
      // Overlapping in s on opposite sides: the corridor between them must stay open.
      const Scalar lo = sq == 1 ? q.ey_max : p.ey_max, hi = sq == 1 ? p.ey_min : q.ey_min;
      if (lo + inflation_.gap_width > hi) c += Scalar(1e4);
    }
    return c;
  }

  const ReferencePath<Scalar>* path_;
  CorridorSettings<Scalar> settings_;
  CorridorInflation<Scalar> inflation_;
  FrenetProjector<Scalar> projector_;
  std::vector<Obstacle<Scalar>> obstacles_, previous_;
  std::vector<PassSide> previous_sides_;
  std::vector<std::uint8_t> previous_frozen_;
  std::vector<ObstacleInterval<Scalar>> intervals_;
  std::vector<PassSide> sides_;
  std::vector<std::uint8_t> frozen_;
  bool stop_at_blockages_{false};  // set_stop_at_blockages()
  std::vector<Index> order_;       // relevant obstacles sorted by s_min
  std::vector<Index> ahead_;       // those not yet passed, nearest first (per step)
  std::vector<Scalar> dp_cost_;
  std::vector<int> dp_from_;
  // map_to_path()'s boundary samples as (s, e_y), 4 boundary_samples (sized at construction)
  std::vector<std::array<Scalar, 2>> outline_;
};

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::CorridorPlanner<double>;
extern template class pathmpc::CorridorPlanner<float>;
#endif
