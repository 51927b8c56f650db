// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file plan.hpp
/// The last applied plan of a controller: its QP solution (the input increments and slacks), the
/// augmented states it predicts, where it started, and its age in shifts; and the plan moved to
/// a new step's nodes, which the moving linearisation, the body rows and the lateral-acceleration
/// rows are taken about (docs/formulation.md §7; §17, "Stage spacing").

#include <pathmpc/common.hpp>
#include <pathmpc/ocp_layout.hpp>
#include <pathmpc/path.hpp>

#include <algorithm>
#include <cmath>

namespace pathmpc {

/// One controller's plan between steps. Sized at construction; nothing allocates after it.
template <typename Scalar>
class Plan {
 public:
  /// `variables`: the QP's unknowns; `augmented`: the augmented state's size (states, inputs);
  /// `fixed_spacing`: the stages have a fixed length (longitudinal control) instead of v Ts, so
  /// the vehicle does not move exactly one stage per step and the plan is interpolated.
  Plan(Index variables, Index augmented, Index horizon, bool fixed_spacing)
      : horizon_(horizon), fixed_spacing_(fixed_spacing) {
    z_.setZero(variables);
    states_.setZero(augmented, horizon);
    if (fixed_spacing_) shifted_.setZero(augmented, horizon);
  }

  /// True once a plan was applied since construction or forget().
  bool exists() const { return exists_; }
  /// Steps since the plan was solved (each fallback_shifted adds one).
  Index age() const { return age_; }
  /// Forgets the plan (reset(), set_path()).
  void forget() {
    exists_ = false;
    age_ = 0;
  }

  /// The QP solution of the plan: input increments, then slacks (OcpLayout's order).
  VectorX<Scalar>& solution() { return z_; }
  /// The QP solution of the plan (read-only).
  const VectorX<Scalar>& solution() const { return z_; }
  /// The augmented states xa_1..xa_N it predicts, (nx + nu) x N.
  MatrixX<Scalar>& states() { return states_; }
  /// The augmented states it predicts (read-only).
  const MatrixX<Scalar>& states() const { return states_; }

  /// A fresh solution `z` becomes the plan (age 0).
  void accept(const VectorX<Scalar>& z) {
    z_ = z;
    age_ = 0;
  }
  /// Fallback: the plan shifted by one stage (the last stage's increments 0), one step older.
  void shift_by_one_stage(const OcpLayout& layout) {
    const Index n = horizon_;
    for (Index i = 0; i < layout.inputs_per_stage(); ++i) {
      for (Index k = 0; k + 1 < n; ++k) z_(layout.increment(k, i)) = z_(layout.increment(k + 1, i));
      z_(layout.increment(n - 1, i)) = Scalar(0);
    }
    ++age_;
  }
  /// The plan was applied from a start at arc length s0 (its states() predicted).
  void applied(Scalar s0) {
    exists_ = true;
    s0_ = s0;
  }

  /// Moves the plan to a step whose first node is at s0 (fixed spacing only; docs/formulation.md
  /// §17, "Stage spacing"): the vehicle moves v Ts, not one stage, per step, so node k + 1 now
  /// lies sigma + k columns into the old plan (sigma = the distance moved, in stages); linear
  /// between columns, the last column held beyond the plan's end.
  void move_to(const ReferencePath<Scalar>& path, Scalar s0, Scalar ds) {
    const Index n = horizon_;
    Scalar moved = s0 - s0_;
    if (path.closed()) moved = path.wrap_s(moved + path.length() / 2) - path.length() / 2;
    const Scalar sigma = std::isfinite(moved) ? std::max(moved / ds, Scalar(0)) : Scalar(1);
    for (Index k = 0; k < n; ++k) {
      const Scalar c = std::min(sigma + Scalar(k), Scalar(n - 1));
      const Index lo = static_cast<Index>(std::floor(c)), hi = std::min(lo + 1, n - 1);
      const Scalar f = c - Scalar(lo);
      for (Index r = 0; r < states_.rows(); ++r)
        shifted_(r, k) = (Scalar(1) - f) * states_(r, lo) + f * states_(r, hi);
    }
  }

  /// Row r of the plan at this step's node s_0 + (k + 1) ds: its column k + 1 (one stage per
  /// step, ds = v Ts), or with fixed spacing the column move_to() interpolated.
  Scalar operator()(Index r, Index k) const {
    return fixed_spacing_ ? shifted_(r, k) : states_(r, std::min(k + 1, horizon_ - 1));
  }

 private:
  Index horizon_;
  bool fixed_spacing_;
  VectorX<Scalar> z_;        // the QP solution of the plan
  MatrixX<Scalar> states_;   // xa_1..xa_N
  MatrixX<Scalar> shifted_;  // the plan at the new nodes (fixed spacing; move_to())
  Scalar s0_{0};             // where the plan started
  bool exists_{false};
  Index age_{0};
};

}  // namespace pathmpc
