// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file body_corridor.hpp
/// The body constraints of docs/formulation.md §12, "Body constraints": points along both long
/// sides of the vehicle, each one's path-frame lateral offset linearised per stage, and each
/// bounded by the corridor over the arc lengths next to it; plus each stage's e_y reference from
/// the preview ("Preview"). The controller's "corridor and body rows" stage: it writes the body
/// rows and bounds of StageData after CorridorPlanner::decide_sides() has chosen the sides.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/footprint.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/stage_data.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace pathmpc {

/// The body points' rows and bounds over the horizon. Sized at construction; build() allocates
/// nothing.
template <typename Scalar>
class BodyCorridor {
 public:
  /// The points of body_side_points(vehicle, points_per_side) (OcpLayout's order: the right
  /// side's, then the left side's).
  /// @throws std::invalid_argument when points_per_side < 2.
  BodyCorridor(const VehicleParameters<Scalar>& vehicle, Index points_per_side,
               Discretisation discretisation)
      : length_(vehicle.length),
        width_(vehicle.width),
        per_side_(points_per_side),
        // Euler takes stage k's curvature at its start, exact at its middle: the grid the body's
        // curvature is read from is offset by half a stage for exact.
        grid_offset_(discretisation == Discretisation::exact ? Scalar(0.5) : Scalar(0)),
        points_(body_side_points(vehicle, points_per_side)),
        lin_(std::size_t(2 * points_per_side)) {
    side_s_lo_.setZero(per_side_);
    side_s_hi_.setZero(per_side_);
    cache_lo_.setZero(per_side_);
    cache_hi_.setZero(per_side_);
  }

  /// The constrained points (body_side_points() order).
  const std::vector<BodyPoint<Scalar>>& points() const { return points_; }
  /// Stages of the last build() whose corridor is narrower than the body somewhere.
  Index closed_stages() const { return closed_; }
  /// The first of them, -1 when there is none.
  Index first_closed() const { return first_closed_; }

  /// Writes every stage's body rows (body_gain_e_y, body_gain_e_psi, body_constant), bounds
  /// (body_bound) and e_y reference into `stage`. `start` is where the plan starts; stage k's
  /// node is start.s + (k + 1) ds, its rows are linearised about (node, e_y(k), e_psi(k)) with
  /// `about_plan` (the previous plan at the new nodes, rows 0 and 1 of `plan_at_nodes`), else
  /// about the path. From the stage that holds the stop point (stop_ahead [m] from start.s) on,
  /// only the road bounds the points; no bound or preview reaches beyond the body's front at the
  /// stop point (front_reach [m] ahead of the rear axle there).
  template <typename PlanAtNodes>
  void build(const CorridorPlanner<Scalar>& planner, const FrenetState<Scalar>& start, Scalar ds,
             const VectorX<Scalar>& kappa, bool about_plan, const PlanAtNodes& plan_at_nodes,
             Scalar stop_ahead, Scalar front_reach, Scalar preview_distance,
             StageData<Scalar>& stage) {
    const Index n = kappa.size();
    // The body's reach in stages: from the rear axle to the middle of the points' reaches
    // (body_point_curvature() averaged over the points at heading 0).
    const Scalar reach_stages = Scalar(0.25) * (points_.front().ahead + points_.back().ahead) / ds;
    // The body's front never passes the stop point's (stop_ahead + front ahead of s_0), so the
    // stages before it do not sweep beyond it either.
    const Scalar front_cap = start.s + stop_ahead + front_reach;
    closed_ = 0;
    first_closed_ = -1;
    for (Index k = 0; k < n; ++k) {
      const FrenetState<Scalar> x{start.s + Scalar(k + 1) * ds,
                                  about_plan ? plan_at_nodes(0, k) : Scalar(0),
                                  about_plan ? plan_at_nodes(1, k) : Scalar(0)};
      linearise_points(k, x, kappa, reach_stages, stage);
      // From the stage that holds the stop point on, the vehicle stands still before it: the
      // stages' body rows take the road alone (the obstacle beyond the stop bounds no plan).
      const bool beyond_stop = stop_ahead - Scalar(k) * ds < ds;
      if (bound_points(planner, k, ds, !beyond_stop, front_cap, stage) > 0) {
        if (closed_ == 0) first_closed_ = k;
        ++closed_;
      }
      stage.e_y_reference(k) = preview_offset(planner, k, ds, front_cap, preview_distance, stage);
    }
  }

 private:
  // Stage k's rows: each point's linearised offset about x, and the arc lengths each position
  // along the side covers. One curvature for the whole body: the stage grid's (kappa) nearest to
  // the middle of the points' reaches (body_point_curvature() averaged over the points at heading
  // 0), which costs no path evaluation. About the path (x = (s, 0, 0): the fixed linearisation)
  // the rows depend on that curvature alone, so an unchanged curvature (a straight or circular
  // stretch) reuses the last ones: these rows are otherwise the largest cost of the corridor.
  void linearise_points(Index k, const FrenetState<Scalar>& x, const VectorX<Scalar>& kappa,
                        Scalar reach_stages, StageData<Scalar>& stage) {
    const Index n = kappa.size();
    const Scalar j = std::round(Scalar(k + 1) + reach_stages - grid_offset_);
    kappa_ = kappa(std::max<Index>(0, std::min<Index>(n - 1, static_cast<Index>(j))));
    const bool about_path = x.e_y == Scalar(0) && x.e_psi == Scalar(0);
    if (about_path && kappa_ == cache_kappa_) {
      // The cached rows, and each position's reach from the cached relative arc lengths
      // (x.s + min_p rel_p = min_p (x.s + rel_p): rounding is monotonic).
      for (Index p = 0; p < 2 * per_side_; ++p) write_row(k, p, x, stage);
      side_s_lo_ = cache_lo_.array() + x.s;
      side_s_hi_ = cache_hi_.array() + x.s;
      return;
    }
    const Scalar c = std::cos(x.e_psi), sn = std::sin(x.e_psi);
    side_s_lo_.setConstant(infinity<Scalar>());
    side_s_hi_.setConstant(-infinity<Scalar>());
    cache_lo_.setConstant(infinity<Scalar>());
    cache_hi_.setConstant(-infinity<Scalar>());
    for (Index p = 0; p < 2 * per_side_; ++p) {
      LinearisedBodyOffset<Scalar>& lin = lin_[std::size_t(p)];
      lin = detail::linearise_body_offset(
          detail::tangent_frame_point(x, points_[std::size_t(p)], c, sn), x.s, kappa_);
      write_row(k, p, x, stage);
      const Index i = p % per_side_;
      side_s_lo_(i) = std::min(side_s_lo_(i), lin.s);
      side_s_hi_(i) = std::max(side_s_hi_(i), lin.s);
      lin.s -= x.s;  // the cache holds s relative to x.s
      cache_lo_(i) = std::min(cache_lo_(i), lin.s);
      cache_hi_(i) = std::max(cache_hi_(i), lin.s);
    }
    cache_kappa_ = about_path ? kappa_ : std::numeric_limits<Scalar>::quiet_NaN();
  }

  // Point p's row at stage k from its linearised offset about x.
  void write_row(Index k, Index p, const FrenetState<Scalar>& x, StageData<Scalar>& stage) const {
    const LinearisedBodyOffset<Scalar>& lin = lin_[std::size_t(p)];
    stage.body_gain_e_y(p, k) = lin.d_e_y;
    stage.body_gain_e_psi(p, k) = lin.d_e_psi;
    stage.body_constant(p, k) = lin.value - lin.d_e_y * x.e_y - lin.d_e_psi * x.e_psi;
  }

  // Stage k's bounds: position i along the sides takes the corridor over the arc lengths from its
  // rear neighbour to its front neighbour, widened by ds (what the body sweeps over the two stage
  // intervals next to the stage), so that an obstacle beside the side between two points bounds
  // both; tightened by the bulge of the straight piece of side between neighbours on a curve.
  // Without `obstacles`, the road's edges alone; no span reaches beyond front_cap (the body's
  // front at the stop point). Returns the number of positions where the corridor is narrower
  // than the body.
  Index bound_points(const CorridorPlanner<Scalar>& planner, Index k, Scalar ds, bool obstacles,
                     Scalar front_cap, StageData<Scalar>& stage) const {
    const Scalar spacing = length_ / Scalar(per_side_ - 1);
    Index closed = 0;
    for (Index i = 0; i < per_side_; ++i) {
      const Index rear = std::max<Index>(i - 1, 0), front = std::min<Index>(i + 1, per_side_ - 1);
      const Scalar to = std::min(side_s_hi_(front) + ds, front_cap);
      const Scalar from = std::min(side_s_lo_(rear) - ds, to);
      const CorridorBounds<Scalar> b =
          obstacles ? planner.bounds_over(from, to) : planner.road_over(from, to);
      const Scalar lower = b.lower + side_bulge(spacing, -kappa_, -b.lower);
      const Scalar upper = b.upper - side_bulge(spacing, kappa_, b.upper);
      stage.body_bound(i, k) = lower;
      stage.body_bound(per_side_ + i, k) = upper;
      if (upper - lower < width_) ++closed;
    }
    return closed;
  }

  // Stage k's e_y reference (docs/formulation.md §12, "Preview"): the offset nearest the path at
  // which the body passes the obstacles beside it and those up to preview_distance beyond its
  // front (ramped in over that distance), 0 where none is in the way. The horizon, v Ts N long,
  // can be shorter than what a swing around the next obstacle needs; without the preview the plan
  // steers back to the path between two obstacles and meets the second too late. Where two
  // obstacles pull apart, the middle of the stage's own corridor.
  Scalar preview_offset(const CorridorPlanner<Scalar>& planner, Index k, Scalar ds,
                        Scalar front_cap, Scalar preview_distance,
                        const StageData<Scalar>& stage) const {
    const Scalar lower = stage.body_bound.col(k).head(per_side_).maxCoeff();
    const Scalar upper = stage.body_bound.col(k).tail(per_side_).minCoeff();
    const Scalar middle =
        std::isfinite(lower) && std::isfinite(upper) ? Scalar(0.5) * (lower + upper) : Scalar(0);
    // Nothing beyond the stop point's front (front_cap) is previewed: a plan that stops before
    // an obstacle does not swerve towards its side (that yaws the body's front corner towards
    // it).
    const Scalar to = std::min(side_s_hi_(per_side_ - 1) + ds, front_cap);
    const Scalar preview = std::min(preview_distance, front_cap - to);
    return planner.preview_offset(std::min(side_s_lo_(0) - ds, to), to, preview, middle);
  }

  Scalar length_, width_;
  Index per_side_;
  Scalar grid_offset_;
  std::vector<BodyPoint<Scalar>> points_;  // body_side_points(): OcpLayout's order
  Index closed_{0}, first_closed_{-1};
  VectorX<Scalar> side_s_lo_, side_s_hi_;          // per position along a side, one stage
  std::vector<LinearisedBodyOffset<Scalar>> lin_;  // the last rows computed, s relative
  VectorX<Scalar> cache_lo_, cache_hi_;            // their reach per position, relative to s
  Scalar kappa_{0};                                // the curvature of this stage's rows
  // lin_ holds the rows about the path at this curvature (NaN: about a plan)
  Scalar cache_kappa_{std::numeric_limits<Scalar>::quiet_NaN()};
};

}  // namespace pathmpc
