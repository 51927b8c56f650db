// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/swept.hpp
/// The motion of a rigid body between known poses and the minimum, over the whole motion, of a
/// function of the pose: what the swept collision check of sim/metrics.hpp needs.
///
/// Motion. Two consecutive known poses ("knots") are joined by one circular arc: the heading
/// turns linearly, psi(f) = psi_a + f dpsi (dpsi wrapped to (-pi, pi]), and the reference point
/// runs on the circle through both positions whose chord turns with half the heading, so that
/// the sub-arc [0, f] has the chord direction psi_a + f dpsi / 2 and the length ratio
/// sin(f dpsi / 2) / sin(dpsi / 2) to the whole chord (a straight line for dpsi = 0). This is
/// the exact motion of the kinematic bicycle with the wheel angle and the speed held between the
/// knots (docs/formulation.md §2), as on each internal step of sim::Plant.
///
/// Bound. Along one arc, a body point at distance r from the reference point moves at most
/// arc (f_b - f_a) + r |dpsi| (f_b - f_a) between fractions f_a and f_b (the reference point's
/// path length plus the rotation's). A signed distance between convex sets is 1-Lipschitz in
/// that displacement (it is the largest gap of the support functions over the directions, and
/// each support function moves no more than the farthest point), so with the values d_a, d_b at
/// the ends of [f_a, f_b] and the displacement D over it, no value inside is below
/// (d_a + d_b - D) / 2 (Piyavskii's bound). swept_minimum() refines, best first, only the pieces
/// whose bound is below the smallest value found, until none is by more than the tolerance.
///
/// Directional bound. Where the value is a signed distance with a known direction n along which
/// it is attained (gap_n = min over the obstacle of n.q - max over the body of n.p equals d),
/// d(f) >= gap_n(f) >= d_a - n.(r(f) - r(f_a)) - reach |psi(f) - psi(f_a)|: only the reference
/// point's motion towards the obstacle counts. Along the arc, whose tangent turns by |dpsi| per
/// unit fraction, n.(r(f) - r(f_a)) <= arc (f - f_a) (n.u_a + |dpsi| (f_b - f_a)) with u_a the
/// tangent at f_a (likewise backwards from f_b). A body gliding past an obstacle, where the
/// distance hardly changes, is then bounded tightly instead of being refined to the tolerance
/// everywhere; each end's slope is the smaller of the two bounds'.

#include <pathmpc/common.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace pathmpc {
namespace detail {

/// The arc from one pose to the next (file comment).
template <typename Scalar>
struct ArcPiece {
  Pose2<Scalar> start{};                           ///< the pose at f = 0
  Vector2<Scalar> chord{Vector2<Scalar>::Zero()};  ///< [m] end position minus start position
  Scalar dpsi{0};                                  ///< [rad] heading change, in (-pi, pi]
  Scalar arc{0};                                   ///< [m] length of the reference point's arc

  /// The unit tangent of the reference point's path at fraction f (the chord turned back by
  /// half the heading change, then forwards by f of it).
  Vector2<Scalar> tangent(Scalar f) const {
    const Scalar angle = std::atan2(chord.y(), chord.x()) + (f - Scalar(0.5)) * dpsi;
    return Vector2<Scalar>(std::cos(angle), std::sin(angle));
  }

  /// The pose at fraction f in [0, 1] of the arc (f = 1: the end's position exactly).
  Pose2<Scalar> at(Scalar f) const {
    const Scalar half = Scalar(0.5) * dpsi;
    const Scalar s = std::sin(half);
    const Scalar ratio = s != Scalar(0) ? std::sin(f * half) / s : f;
    const Scalar turn = (f - Scalar(1)) * half;  // the sub-chord's direction from the chord's
    const Scalar c = std::cos(turn), sn = std::sin(turn);
    return Pose2<Scalar>{start.x + ratio * (c * chord.x() - sn * chord.y()),
                         start.y + ratio * (sn * chord.x() + c * chord.y()),
                         wrap_angle(start.yaw + f * dpsi)};
  }
};

/// The arc from pose a to pose b.
template <typename Scalar>
ArcPiece<Scalar> arc_piece(const Pose2<Scalar>& a, const Pose2<Scalar>& b) {
  ArcPiece<Scalar> p;
  p.start = a;
  p.chord = Vector2<Scalar>(b.x - a.x, b.y - a.y);
  p.dpsi = wrap_angle(b.yaw - a.yaw);
  const Scalar half = Scalar(0.5) * p.dpsi;
  const Scalar s = std::sin(half);
  p.arc = s != Scalar(0) ? p.chord.norm() * (half / s) : p.chord.norm();
  return p;
}

/// Where swept_minimum() found its value: fraction `fraction` in [0, 1) of the piece from knot
/// `knot` to the next (fraction 0: the knot itself).
template <typename Scalar>
struct SweptMinimum {
  Scalar value{infinity<Scalar>()};  ///< the smallest value found; +inf: none finite
  std::size_t knot{0};
  Scalar fraction{0};
  bool found{false};  ///< a finite value was found
};

/// A piece or a group of pieces still to examine, with the lower bound of its values.
template <typename Scalar>
struct SweptCandidate {
  Scalar bound{0};
  std::size_t index{0};  ///< the group, or the piece (its first knot)
  bool group{false};
  Scalar fa{0}, fb{1}, da{0}, db{0};  ///< a piece's sub-interval and the values at its ends
  /// the directions of the values at the ends (zero: none known)
  Vector2<Scalar> na{Vector2<Scalar>::Zero()}, nb{Vector2<Scalar>::Zero()};
};

/// The value and its direction at one pose (swept_minimum()'s `value`).
template <typename Scalar>
struct SweptValue {
  Scalar value{0};
  Vector2<Scalar> direction{Vector2<Scalar>::Zero()};  ///< zero: not known
};

/// The lower bound of the values over [c.fa, c.fb] of piece p from those at its ends (file
/// comment: the Lipschitz bound with `rate`, the directional one with `reach`).
template <typename Scalar>
Scalar piece_bound(const ArcPiece<Scalar>& p, Scalar rate, Scalar reach,
                   const SweptCandidate<Scalar>& c) {
  const Scalar w = c.fb - c.fa, turn = std::abs(p.dpsi);
  Scalar sa = rate, sb = rate;  // slopes per unit fraction, away from each end
  if (c.na.x() != Scalar(0) || c.na.y() != Scalar(0))
    sa = std::min(sa, p.arc * (c.na.dot(p.tangent(c.fa)) + turn * w) + reach * turn);
  if (c.nb.x() != Scalar(0) || c.nb.y() != Scalar(0))
    sb = std::min(sb, p.arc * (turn * w - c.nb.dot(p.tangent(c.fb))) + reach * turn);
  // The minimum over [fa, fb] of max(da - (f - fa) sa, db - (fb - f) sb): at an end, or where
  // the two lines cross.
  Scalar bound = std::min(std::max(c.da, c.db - w * sb), std::max(c.da - w * sa, c.db));
  if (sa + sb > Scalar(0)) {
    const Scalar t = (c.da - c.db + w * sb) / (sa + sb);  // the crossing's f - fa
    if (t > Scalar(0) && t < w) bound = std::min(bound, c.da - t * sa);
  }
  return bound;
}

/// The minimum of value(pose) over the motion through `knots` (file comment).
/// @param knots        the known poses in time order; pieces[j] joins knots[j] to knots[j + 1]
/// @param pieces       arc_piece(knots[j], knots[j + 1]), knots.size() - 1 of them
/// @param rates        per piece, >= the largest displacement of a body point per unit fraction
/// @param group_start  the groups of pieces (the samples): group g holds the knots
///                     group_start[g] .. group_start[g + 1] (inclusive); the last entry is the
///                     last knot
/// @param group_bound  group_bound(g): a lower bound of the values over group g (cheap)
/// @param value        value(pose): a SweptValue, 1-Lipschitz in the displacement of a body
///                     point, with the direction along which it is attained when known
/// @param reach        [m] the farthest body point from the reference point
/// @param tolerance    [m] > 0: the result is within it of the minimum over the motion
/// @param heap         storage reused between calls
template <typename Scalar, typename GroupBound, typename Value>
SweptMinimum<Scalar> swept_minimum(const std::vector<Pose2<Scalar>>& knots,
                                   const std::vector<ArcPiece<Scalar>>& pieces,
                                   const std::vector<Scalar>& rates,
                                   const std::vector<std::size_t>& group_start,
                                   GroupBound group_bound, Value value, Scalar reach,
                                   Scalar tolerance, std::vector<SweptCandidate<Scalar>>& heap) {
  SweptMinimum<Scalar> best;
  // Earlier wins a tie, so that a constant distance reports its first approach.
  auto consider = [&](Scalar v, std::size_t knot, Scalar f) {
    if (v < best.value ||
        (v == best.value && (knot < best.knot || (knot == best.knot && f < best.fraction)))) {
      best.value = v;
      best.knot = knot;
      best.fraction = f;
      best.found = true;
    }
  };
  const auto later = [](const SweptCandidate<Scalar>& a, const SweptCandidate<Scalar>& b) {
    return a.bound > b.bound;
  };
  auto push = [&](const SweptCandidate<Scalar>& c) {
    // NaN bounds fail the test: a piece without a finite bound is never examined.
    if (!(c.bound < best.value - tolerance)) return;
    heap.push_back(c);
    std::push_heap(heap.begin(), heap.end(), later);
  };
  auto push_piece = [&](std::size_t j, Scalar fa, Scalar fb, const SweptValue<Scalar>& a,
                        const SweptValue<Scalar>& b) {
    // Below this width a bisection no longer moves the pose in Scalar's precision.
    if (!(fb - fa > Scalar(64) * std::numeric_limits<Scalar>::epsilon())) return;
    SweptCandidate<Scalar> c{Scalar(0), j,       false,       fa,         fb,
                             a.value,   b.value, a.direction, b.direction};
    c.bound = piece_bound(pieces[j], rates[j], reach, c);
    push(c);
  };

  heap.clear();
  const std::size_t groups = group_start.empty() ? 0 : group_start.size() - 1;
  for (std::size_t g = 0; g < groups; ++g)
    push(SweptCandidate<Scalar>{group_bound(g), g, true, 0, 1, 0, 0});
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), later);
    const SweptCandidate<Scalar> c = heap.back();
    heap.pop_back();
    if (!(c.bound < best.value - tolerance)) break;  // nothing left can be lower
    if (c.group) {
      const std::size_t first = group_start[c.index], last = group_start[c.index + 1];
      SweptValue<Scalar> previous = value(knots[first]);
      consider(previous.value, first, Scalar(0));
      for (std::size_t j = first; j < last; ++j) {
        const SweptValue<Scalar> next = value(knots[j + 1]);
        consider(next.value, j + 1, Scalar(0));
        push_piece(j, Scalar(0), Scalar(1), previous, next);
        previous = next;
      }
    } else {
      const Scalar fm = Scalar(0.5) * (c.fa + c.fb);
      const SweptValue<Scalar> mid = value(pieces[c.index].at(fm));
      consider(mid.value, c.index, fm);
      push_piece(c.index, c.fa, fm, SweptValue<Scalar>{c.da, c.na}, mid);
      push_piece(c.index, fm, c.fb, mid, SweptValue<Scalar>{c.db, c.nb});
    }
  }
  return best;
}

}  // namespace detail
}  // namespace pathmpc
