// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/settings.hpp
/// Settings of the dense active-set QP solver (ActiveSetSolver). An aggregate with in-class
/// defaults that suit the scalar type; validate() throws std::invalid_argument on a bad field.
/// See docs/formulation.md §14.

#include <pathmpc/detail/validate.hpp>
#include <pathmpc/settings_table.hpp>

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace pathmpc {

/// The solver's heuristic factors that do not depend on the precision (scale-free: they multiply
/// a tolerance, a count or eps_mach), the same for float and double (docs/formulation.md §14).
template <typename Scalar>
struct QpScaleFreeDefaults {
  /// Gram–Schmidt is repeated when the remainder keeps less than this part of a unit normal.
  static constexpr Scalar reorthogonalise = Scalar(0.7071067811865476);
  /// Rounding level of a'x, in units of eps_mach |a|_1 |x|_inf, added to the violation tolerance.
  static constexpr Scalar rounding = Scalar(16);
  /// H counts as ill-conditioned (refinement from the start) when its condition estimate exceeds
  /// refine_condition / sqrt(eps_mach).
  static constexpr Scalar refine_condition = Scalar(0.01);
  /// Screened row values: the path of v since the last full A x is lengthened by this factor
  /// against the rounding of the unit normals and of the norms (§14 "Cost per iteration").
  static constexpr Scalar screen_margin = Scalar(1.001);
  /// A dependent constraint violated by less than noise x its tolerance is taken as rounding.
  static constexpr Scalar noise = Scalar(1000);
  /// H positive definite but the solution's relative stationarity error above
  /// prox_switch x dual_tol: H is treated as semidefinite (proximal iterations).
  static constexpr Scalar prox_switch = Scalar(1000);
  /// Repeated working sets seen among the last cycle_history additions count as cycling.
  static constexpr std::size_t cycle_history = 32;
  /// Refinement steps per primal iterate once the working sets cycle with refinement on.
  static constexpr int cycle_refine_steps = 2;
  /// Factor by which a cycle widens the violation tolerance [-].
  static constexpr Scalar cycle_widen = Scalar(10);
  /// Largest widening of the violation tolerance by the cycle guard [-].
  static constexpr Scalar cycle_widen_max = Scalar(1000);
  /// Still cycling at cycle_widen_max: the iterate is optimal when no constraint is violated by
  /// more than cycle_accept x the tolerance; otherwise the status is QpStatus::cycling [-].
  static constexpr Scalar cycle_accept = Scalar(10000);
};

/// Default tolerances of the QP solver for one scalar type (and, inherited, the scale-free
/// factors of QpScaleFreeDefaults).
template <typename Scalar>
struct QpDefaultTolerances;

/// Defaults for double precision.
template <>
struct QpDefaultTolerances<double> : QpScaleFreeDefaults<double> {
  static constexpr double primal = 1e-9;         ///< relative constraint violation
  static constexpr double dual = 1e-9;           ///< relative multiplier sign / stationarity
  static constexpr double zero = 1e-10;          ///< linear dependence and pivot threshold
  static constexpr double prox_eps = 1e-6;       ///< first proximal weight, relative to max |H_ii|
  static constexpr double prox_eps_min = 1e-10;  ///< smallest proximal weight, relative
  static constexpr double nonconvex = 1e-5;      ///< eigenvalue bound, relative to |H|_inf
};

/// Defaults for single precision (looser: float has about 7 significant digits).
template <>
struct QpDefaultTolerances<float> : QpScaleFreeDefaults<float> {
  static constexpr float primal = 1e-5f;        ///< relative constraint violation
  static constexpr float dual = 1e-5f;          ///< relative multiplier sign / stationarity
  static constexpr float zero = 1e-5f;          ///< linear dependence and pivot threshold
  static constexpr float prox_eps = 1e-3f;      ///< first proximal weight, relative to max |H_ii|
  static constexpr float prox_eps_min = 1e-5f;  ///< smallest proximal weight, relative
  static constexpr float nonconvex = 1e-3f;     ///< eigenvalue bound, relative to |H|_inf
};

/// Settings of ActiveSetSolver<Scalar>. All tolerances are dimensionless (relative); each field's
/// rule: settings_table().
template <typename Scalar>
struct QpSettings {
  static_assert(std::is_floating_point<Scalar>::value, "QpSettings needs a floating-point Scalar");

  /// A constraint lo <= a'x <= up counts as satisfied when its violation is at most
  /// primal_tol * (1 + |bound|).
  Scalar primal_tol = QpDefaultTolerances<Scalar>::primal;
  /// Multipliers of the wrong sign smaller than dual_tol (relative to the largest one) are taken
  /// as zero; the proximal outer loop stops when its stationarity error
  /// eps * |x_k+1 - x_k|_inf is at most dual_tol * (1 + |g|_inf).
  Scalar dual_tol = QpDefaultTolerances<Scalar>::dual;
  /// A constraint whose normal has a component of relative size below zero_tol outside the span of
  /// the active normals counts as linearly dependent on them; Cholesky pivots below
  /// zero_tol * max H_ii mean that H is only semidefinite.
  Scalar zero_tol = QpDefaultTolerances<Scalar>::zero;
  /// Most working-set changes (additions plus removals) in one solve, over all proximal steps.
  int max_iterations = 10000;
  /// Wall-clock budget of one solve [s]; 0 = none.
  double time_limit = 0.0;

  /// Proximal-point outer iterations, used only when H is singular (positive semidefinite):
  /// each step solves the QP with H + eps I and gradient g - eps x_k.
  /// First eps, relative to max(max_i H_ii, 1) [-].
  Scalar prox_eps = QpDefaultTolerances<Scalar>::prox_eps;
  /// Smallest eps the adaptive rule may reach, relative like prox_eps [-].
  Scalar prox_eps_min = QpDefaultTolerances<Scalar>::prox_eps_min;
  /// Most proximal steps in one solve.
  int max_prox_iterations = 1000;
  /// H counts as nonconvex when H + nonconvex_tol * max(|H|_inf, 1) I is not positive definite;
  /// smaller negative eigenvalues are taken as rounding errors of a semidefinite H (data given to
  /// 8 digits, say) and are absorbed by the proximal weight [-].
  Scalar nonconvex_tol = QpDefaultTolerances<Scalar>::nonconvex;
  /// When H + eps I is not positive definite, eps is multiplied by prox_eps_raise (up to the
  /// nonconvexity bound) until it is [-].
  Scalar prox_eps_raise = Scalar(10);
  /// Slow proximal convergence: a step counts as slow when |x_k+1 - x_k|_inf exceeds
  /// prox_slow_ratio times the previous one [-].
  Scalar prox_slow_ratio = Scalar(0.5);
  /// After prox_slow_steps slow steps in a row eps is multiplied by prox_eps_shrink (not below
  /// prox_eps_min) and H + eps I refactorised.
  int prox_slow_steps = 3;
  /// Factor on eps after slow convergence [-].
  Scalar prox_eps_shrink = Scalar(0.01);

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using Q = QpSettings;
    const Rule count = Rule().at_least(1);
    const Rule fraction = Rule().above(0).below(1);
    return make_settings_table(
        "QpSettings",
        setting("primal_tol", &Q::primal_tol, Unit::none, Rule::positive(),
                "a constraint counts as satisfied when violated by at most primal_tol (1 + "
                "|bound|)"),
        setting("dual_tol", &Q::dual_tol, Unit::none, Rule::positive(),
                "multipliers of the wrong sign below this (relative) count as zero; the proximal "
                "loop's stationarity tolerance"),
        setting("zero_tol", &Q::zero_tol, Unit::none, fraction,
                "linear dependence of a normal on the active ones, and the Cholesky pivot "
                "threshold (relative)"),
        setting("max_iterations", &Q::max_iterations, Unit::none, count,
                "the most working-set changes (additions plus removals) of one solve"),
        setting("time_limit", &Q::time_limit, Unit::second, Rule::non_negative().note("0: none"),
                "the wall-clock budget of one solve"),
        setting("prox_eps", &Q::prox_eps, Unit::none, Rule::positive(),
                "the first proximal weight (semidefinite H), relative to max(max_i H_ii, 1)"),
        setting("prox_eps_min", &Q::prox_eps_min, Unit::none, Rule::positive(),
                "the smallest proximal weight, relative like prox_eps; <= prox_eps"),
        setting("max_prox_iterations", &Q::max_prox_iterations, Unit::none, count,
                "the most proximal steps of one solve"),
        setting("nonconvex_tol", &Q::nonconvex_tol, Unit::none, Rule::positive(),
                "H counts as nonconvex when H + nonconvex_tol max(|H|_inf, 1) I is not positive "
                "definite"),
        setting("prox_eps_raise", &Q::prox_eps_raise, Unit::none, Rule().finite().above(1),
                "the factor that raises eps while H + eps I is not positive definite"),
        setting("prox_slow_ratio", &Q::prox_slow_ratio, Unit::none, fraction,
                "a proximal step is slow when it is longer than this times the previous one"),
        setting("prox_slow_steps", &Q::prox_slow_steps, Unit::none, count,
                "slow steps in a row before eps shrinks"),
        setting("prox_eps_shrink", &Q::prox_eps_shrink, Unit::none, fraction,
                "the factor on eps after slow convergence"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first bad field and its value.
  void validate() const {
    validate_fields(*this, settings_table());
    detail::require(prox_eps_min <= prox_eps, "QpSettings", "prox_eps_min", double(prox_eps_min),
                    "<= prox_eps");
  }
};

}  // namespace pathmpc
