// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// Plan (plan.hpp): the previous plan at a new step's nodes against the interpolation written out
// here from its definition (docs/formulation.md §17, "Stage spacing"), and the fallback's shift.
#include <pathmpc/ocp_layout.hpp>
#include <pathmpc/plan.hpp>

#include "test_helpers.hpp"

#include <cmath>

using namespace pathmpc;

namespace {

// A plan of 3 augmented rows over 4 stages whose entry (r, k) is 10 r + k^2 (not linear in k, so
// an interpolation between the wrong columns shows).
template <typename S>
void plan_fill_states(Plan<S>& plan) {
  for (Index r = 0; r < 3; ++r)
    for (Index k = 0; k < 4; ++k) plan.states()(r, k) = S(10 * r + k * k);
}

template <typename S>
ReferencePath<S> plan_line(double length) {
  MatrixX<S> wp(2, 2);
  wp << S(0), S(0), S(length), S(0);
  return ReferencePath<S>(wp);
}

}  // namespace

TEMPLATE_TEST_CASE("Plan: one stage per step reads the next column, the last one held", "[plan]",
                   float, double) {
  using S = TestType;
  Plan<S> plan(5, 3, 4, false);
  plan_fill_states(plan);
  for (Index r = 0; r < 3; ++r)
    for (Index k = 0; k < 4; ++k)
      CHECK(plan(r, k) == S(10 * r + std::min<Index>(k + 1, 3) * std::min<Index>(k + 1, 3)));
}

TEMPLATE_TEST_CASE("Plan: with a fixed stage length the plan is interpolated at the new nodes",
                   "[plan]", float, double) {
  using S = TestType;
  const ReferencePath<S> path = plan_line<S>(100.0);
  const S ds = S(0.5);
  for (const double moved_stages : {0.0, 0.25, 1.0, 1.5, 2.75, 10.0}) {
    Plan<S> plan(5, 3, 4, true);
    plan_fill_states(plan);
    plan.applied(S(20));
    plan.move_to(path, S(20) + S(moved_stages) * ds, ds);
    for (Index k = 0; k < 4; ++k) {
      // Node k + 1 of the new step lies moved + k columns into the old plan, held at column 3.
      const double c = std::min(moved_stages + double(k), 3.0);
      const double lo = std::floor(c), f = c - lo, hi = std::min(lo + 1, 3.0);
      for (Index r = 0; r < 3; ++r) {
        const double expected = (1 - f) * (10 * r + lo * lo) + f * (10 * r + hi * hi);
        CHECK(double(plan(r, k)) == Approx(expected).epsilon(pathmpc_test::Tol<S>::tight));
      }
    }
  }
}

TEMPLATE_TEST_CASE("Plan: across the seam of a closed path the distance moved stays small",
                   "[plan]", float, double) {
  using S = TestType;
  MatrixX<S> wp(4, 2);
  wp << S(0), S(0), S(10), S(0), S(10), S(10), S(0), S(10);
  const ReferencePath<S> square(wp, true);
  const S ds = S(0.5), L = square.length();
  Plan<S> plan(5, 3, 4, true);
  plan_fill_states(plan);
  plan.applied(L - S(0.25));         // the last plan started just before the seam
  plan.move_to(square, S(0.5), ds);  // this one just after it: 0.75 m = 1.5 stages moved
  for (Index k = 0; k < 4; ++k) {
    const double c = std::min(1.5 + double(k), 3.0);
    const double lo = std::floor(c), f = c - lo, hi = std::min(lo + 1, 3.0);
    CHECK(double(plan(0, k)) ==
          Approx((1 - f) * lo * lo + f * hi * hi).epsilon(pathmpc_test::Tol<S>::tight));
  }
}

TEST_CASE("Plan: the fallback shifts every input's increments one stage earlier", "[plan]") {
  const OcpLayout layout(4, 2, 2);
  Plan<double> plan(layout.num_variables(), 5, 4, true);
  for (Index j = 0; j < layout.num_variables(); ++j) plan.solution()(j) = double(j + 1);
  const VectorX<double> before = plan.solution();
  plan.shift_by_one_stage(layout);
  CHECK(plan.age() == 1);
  for (Index i = 0; i < 2; ++i) {
    for (Index k = 0; k + 1 < 4; ++k)
      CHECK(plan.solution()(layout.increment(k, i)) == before(layout.increment(k + 1, i)));
    CHECK(plan.solution()(layout.increment(3, i)) == 0.0);
  }
  // The slacks are not increments: they stay.
  for (Index j = layout.num_variables() - layout.num_slacks(); j < layout.num_variables(); ++j)
    CHECK(plan.solution()(j) == before(j));
  plan.accept(before);
  CHECK(plan.age() == 0);
  CHECK(plan.solution() == before);
}
