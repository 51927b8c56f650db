// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/active_set.hpp
/// ActiveSetSolver: a dense dual active-set method (Goldfarb–Idnani type) for convex QPs in the
/// QpProblem standard form (docs/formulation.md §14; no thesis equation: the thesis solved its QP,
/// Eq. (14), with MATLAB's quadprog)
///
///     minimise    1/2 x' H x + g' x (+ objective_constant)
///     subject to  lb  <= x   <= ub       (n simple bounds)
///                 lbA <= A x <= ubA      (m general rows; lbA = ubA is an equality)
///
/// Method. With H = L L' (Cholesky, kept while H does not change) and v = L' x + L^-1 g the QP is
/// a least-distance problem min 1/2 |v|^2 over the half-spaces c_j' v >= e_j with normals
/// c_j = +-L^-1 a_j (a_j = e_j for a bound), kept normalised as the rows of an (n+m) x n matrix
/// that is recomputed only when H or A change (a blocked triangular solve). The working set's
/// normals are factorised as C_W = Q R (Q: n x q with orthonormal columns, R: q x q upper
/// triangular; kept by detail::WorkingSetFactorization, qp/detail/working_set_factorization.hpp);
/// adding a constraint costs O(n q) (classical Gram–Schmidt, reorthogonalised when needed),
/// removing one O(n q) Givens rotations; nothing is refactorised in the iteration. Each
/// iteration adds the most violated constraint (violation scaled by |L^-1 a_j|), removing blocking
/// constraints on the way (dual ascent: the dual objective rises strictly at every addition, so
/// working sets do not repeat). A constraint whose normal is linearly dependent on the active ones
/// moves only the dual variables; when no active constraint can leave, the problem is infeasible.
///
/// Semidefinite H (LP-like problems): proximal-point outer iterations x_k+1 = argmin of the QP
/// with H + eps I and g - eps x_k, each warm-started from the previous working set with the same
/// factorisation; eps starts at QpSettings::prox_eps (relative to max H_ii) and shrinks when the
/// outer iteration converges slowly.
///
/// Warm start. The solver keeps its final working set (working_set()); the next solve starts from
/// it, or from one the caller sets (set_working_set(), clear_working_set()). A working set that is
/// unchanged and whose H and A are unchanged reuses its factorisation; any other is factorised in
/// O(n q^2). Bad entries (pointing at an absent bound, linearly dependent, of the wrong sign) are
/// dropped on the way, so any working set gives the correct optimum.
///
/// Accuracy. A constraint counts as violated when lo - a'x (or a'x - up) exceeds
/// primal_tol * (1 + |bound|) + 16 eps_mach |a|_1 |x|_inf (the rounding level of a'x). When
/// H is badly conditioned (estimate above 0.01 / sqrt(eps_mach)) or semidefinite, every primal
/// iterate gets one step of iterative refinement in the original space. In exact arithmetic no
/// working set repeats; should one repeat (rounding at a degenerate vertex), the solver turns on
/// refinement, then refines twice, then widens the violation tolerance tenfold, at most 1000-fold,
/// for the rest of that solve (the result still reports the true residuals); if it still cycles,
/// the status is QpStatus::cycling (after a switch to proximal iterations when H was positive
/// definite). A dependent constraint is declared infeasible only after refinement has confirmed
/// its violation. The numbers are the named members of QpDefaultTolerances (docs/formulation.md
/// §14, "Accuracy").
///
/// Iterations (QpResult::iterations) count working-set changes: additions plus removals, the
/// removals that make a warm-start working set dual feasible included; factorising a warm-start
/// working set is not counted.
///
/// Cost: no allocation and no exception in solve(); all workspace is sized by the constructor or
/// reserve() (about n (3n + 2m) scalars plus the (n+m) x n normals, kept twice: as rows and as
/// contiguous columns). Per iteration O(n m) for the constraint values A x (over A's rows sorted
/// so that the product skips its zero blocks, detail::PackedRows, when that saves a fifth or
/// more: condensed MPC rows are stage-lower-triangular) and O(n q) for the factors; x = L^-T v'
/// is a product with the stored L^-T when H is well conditioned. From the third point of a solve
/// on (stored L^-T, no refinement) only the rows that v's path may have brought to a bound are
/// recomputed (a row's scaled slack moves by at most |dv|), all of them again before a point is
/// accepted. After a full step the multipliers move along the dual direction (O(q)); they are
/// recomputed as R^-1 R^-T e before a point is accepted. A new H costs O(n^3 / 3) for the
/// Cholesky factor and O(n^2 (n + m)) for the transformed normals, a new A (H kept) O(n^2 m).

#include <pathmpc/common.hpp>
#include <pathmpc/qp/detail/packed_rows.hpp>
#include <pathmpc/qp/detail/working_set_factorization.hpp>
#include <pathmpc/qp/problem.hpp>
#include <pathmpc/qp/result.hpp>
#include <pathmpc/qp/settings.hpp>

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>

namespace pathmpc {

/// Dense dual active-set QP solver. Scalar: float or double.
template <typename Scalar>
class ActiveSetSolver {
 public:
  using Vector = VectorX<Scalar>;  ///< dynamic column vector of Scalar
  using Matrix = MatrixX<Scalar>;  ///< dynamic column-major matrix of Scalar
  /// One entry per constraint, the n bounds first, then the m general rows:
  /// -1 = active at its lower bound, +1 = active at its upper bound, 0 = inactive.
  /// An equality (lower = upper) is active with either sign.
  using WorkingSet = Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1>;

  static constexpr std::int8_t kInactive = 0;  ///< WorkingSet entry: not in the working set
  static constexpr std::int8_t kAtLower = -1;  ///< WorkingSet entry: active at its lower bound
  static constexpr std::int8_t kAtUpper = 1;   ///< WorkingSet entry: active at its upper bound

  /// An empty solver (n = m = 0); call reserve() before solve().
  ActiveSetSolver() = default;
  /// A solver for n variables and m general rows. @throws std::invalid_argument on bad settings or
  /// n < 0, m < 0.
  ActiveSetSolver(Index n, Index m, const QpSettings<Scalar>& settings = QpSettings<Scalar>());

  /// Allocates all workspace for n variables and m general rows; forgets the factorisation and
  /// clears the working set. @throws std::invalid_argument when n < 0 or m < 0.
  void reserve(Index n, Index m);

  /// @throws std::invalid_argument (from QpSettings::validate()) naming the bad field.
  void set_settings(const QpSettings<Scalar>& settings);
  /// The settings in use.
  const QpSettings<Scalar>& settings() const { return settings_; }

  /// Solves qp (sizes must be those of reserve(), otherwise the status is invalid_input).
  /// update_mask (QpUpdate bits) says what changed since the previous solve: without
  /// kQpUpdateHessian the Cholesky factor of H is kept; without kQpUpdateConstraints (and H kept)
  /// the transformed constraint normals are kept too; without kQpUpdateGradient (H kept and
  /// positive definite) w = L^-1 g is kept; without kQpUpdateBounds (normals kept) the bounds and
  /// their classification are kept. g and the bounds are checked for NaN/Inf at every solve. The
  /// first solve after reserve() and a solve after a failure recompute what they need. On an
  /// unchanged QP a mask without kQpUpdateGradient / kQpUpdateBounds gives bit-for-bit the result
  /// with them; a mask that claims data unchanged when they did change gives wrong results
  /// (docs/formulation.md §14, "Update mask").
  /// Never throws, never allocates; returns result() (valid until the next solve).
  const QpResult<Scalar>& solve(const QpProblem<Scalar>& qp,
                                std::uint32_t update_mask = kQpUpdateAll);

  /// The result of the last solve() (status invalid_input before the first).
  const QpResult<Scalar>& result() const { return result_; }

  /// Final working set of the last solve (the start of the next). See WorkingSet.
  const WorkingSet& working_set() const { return ws_; }
  /// Overwrites the working set the next solve starts from. Any values are accepted (entries that
  /// are not -1/0/+1 or point at an absent bound are ignored).
  /// @throws std::invalid_argument when ws.size() != n + m.
  void set_working_set(const Eigen::Ref<const WorkingSet>& ws);
  /// The next solve starts cold: empty working set, and (semidefinite H) the proximal iterations
  /// start from x = 0 rather than from the last solution, so that it repeats a new solver's solve.
  void clear_working_set();

  /// n, as given to the constructor or reserve().
  Index num_variables() const { return n_; }
  /// m (general rows), as given to the constructor or reserve().
  Index num_constraints() const { return m_; }
  /// Number of constraints in the working set (after a solve: the active set).
  Index num_active() const { return fact_.size(); }
  /// The proximal weight eps of the last solve (0 when H was positive definite).
  Scalar prox_weight() const { return psd_ ? eps_ : Scalar(0); }

 private:
  using Clock = std::chrono::steady_clock;
  using IndexVector = Eigen::Matrix<Index, Eigen::Dynamic, 1>;
  using ByteVector = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>;
  using Side = std::int8_t;  // kAtLower or kAtUpper (the WorkingSet convention)
  using Tol = QpDefaultTolerances<Scalar>;

  enum : std::uint8_t { kHasLower = 1, kHasUpper = 2, kEquality = 4 };
  enum class AddResult { added, infeasible, retry };
  enum class CycleCheck { none, escalated, accepted, cycling };
  // The most violated constraint outside the working set (select_violated).
  struct Violated {
    Index index = -1;       // -1: none
    Side side = kInactive;  // the violated side
    Scalar slack{0};        // a'x - lo (lower) or up - a'x (upper), scaled by 1 / nu: < 0
    Scalar noise{0};        // noise x its violation tolerance, scaled like slack
  };

  // solve() and its input
  void start_solve();
  bool sizes_match(const QpProblem<Scalar>& qp) const;
  QpStatus check_input(const QpProblem<Scalar>& qp, std::uint32_t mask) const;
  QpStatus prepare(const QpProblem<Scalar>& qp, std::uint32_t mask);
  QpStatus run(const QpProblem<Scalar>& qp, std::uint32_t mask);
  // factorisation of H and the transformed normals
  QpStatus factorize(const MatrixX<Scalar>& H);
  bool cholesky(const MatrixX<Scalar>& H, Scalar shift, Scalar min_pivot);
  void compute_normals(const MatrixX<Scalar>& A);
  void transform_normals(const MatrixX<Scalar>& A);
  void normalise_normals(const MatrixX<Scalar>& A);
  bool estimate_ill_conditioned() const;
  void store_inverse_factor();
  QpStatus classify_constraints();
  QpStatus classify_with_zero_rows();
  // working set
  void load_working_set();
  bool sanitise_requested(Index& n_drop, Index& n_add);
  void update_working_set();
  void refactorise_working_set();
  void set_normal(Index j, Side side);
  bool append_if_independent(Index j, Side side);
  void push_working(Index j, Side side, Scalar rho, Scalar lambda, Scalar e);
  void drop(Index k);
  // iterations
  QpStatus solve_prox(const QpProblem<Scalar>& qp);
  void shrink_prox_weight(const QpProblem<Scalar>& qp, Scalar& eps_floor);
  QpStatus solve_inner(const QpProblem<Scalar>& qp);
  void restart_iterate();
  CycleCheck check_cycle(const QpProblem<Scalar>& qp, std::size_t& hist_pos);
  void set_gradient(const VectorX<Scalar>& g);
  Scalar rhs_of(Index j, Side side) const;
  bool restore_dual_feasibility(bool y_current = false);
  void refresh_multipliers();
  void clamp_multipliers();
  void compute_primal(const QpProblem<Scalar>& qp, bool screened = false);
  void compute_row_values(const QpProblem<Scalar>& qp);
  void screen_row_values();
  void reset_screening();
  void refine_primal(const QpProblem<Scalar>& qp);
  void update_rounding_level();
  Violated select_violated() const;
  Violated select_violated_vectorised(Index count) const;
  Violated select_violated_screened() const;
  Violated select_violated_with_equalities() const;
  Violated describe_violated(Index p, Side side) const;
  template <typename Shortfall, typename Tolerance, typename Norm1>
  static auto beyond_tolerance(const Shortfall& shortfall, const Tolerance& tol,
                               const Norm1& anorm1, Scalar boost, Scalar round);
  AddResult add_constraint(const Violated& p);
  Index blocking_constraint(Scalar& t1);
  void take_full_step(const Violated& p, Scalar rho, Scalar lam_p, Scalar t, bool dropped);
  QpStatus switch_to_prox(const QpProblem<Scalar>& qp);
  bool out_of_time() const;
  // result
  void finish(const QpProblem<Scalar>& qp, QpStatus status);
  void report_failure(QpStatus status);
  Scalar stationarity_error(const QpProblem<Scalar>& qp);

  QpSettings<Scalar> settings_{};
  QpResult<Scalar> result_{};
  Index n_ = 0;
  Index m_ = 0;

  // Factorisation of H + eps I and the transformed constraint normals (§14 "Method").
  Matrix L_;       // n x n, lower triangle: Cholesky factor of H + eps I
  Matrix Kt_;      // (n+m) x n: row j = (L^-1 a_j / nu_j)', the normal c_j
  Matrix C_;       // n x (n+m): Kt_ transposed, column j = c_j (what the iterations read)
  Vector inv_nu_;  // n+m: 1 / |L^-1 a_j| (0 for a zero row)
  Vector anorm1_;  // n+m: |a_j|_1 (1 for a bound)
  Vector lrow_;    // n: a row segment of L (transform_normals)
  detail::PackedRows<Scalar> packed_;  // A sorted to skip its zero blocks in A x
  Scalar eps_{0};                      // proximal weight in L_
  Scalar h_scale_{0};                  // max(max_i H_ii, 1)
  Matrix Linv_t_;                      // n x n, upper triangle: L^-T (store_inverse_factor)
  bool explicit_inverse_ = false;      // x = Linv_t_ (v - w) rather than a triangular solve
  bool screening_ = false;             // screened row values (with explicit_inverse_, large A)
  bool psd_ = false;                   // H only semidefinite: proximal outer loop
  bool factor_valid_ = false;
  bool normals_valid_ = false;
  bool classified_ = false;      // lo_, up_, kind_, tolerances are those of the last bounds seen
  bool plain_gradient_ = false;  // w_ = L^-1 g of the last g seen (no proximal term)

  // Working set and its factorisation C_W = Q R.
  detail::WorkingSetFactorization<Scalar> fact_;
  IndexVector widx_;  // n: constraint index of each working-set position
  Eigen::Matrix<Side, Eigen::Dynamic, 1> wside_;  // n: side of each position (kAtLower/kAtUpper)
  Vector lam_;                                    // n: scaled multipliers (>= 0 for inequalities)
  Vector ew_;       // n: scaled right-hand sides e_j of the working set
  WorkingSet act_;  // n+m: the working set that fact_ represents
  WorkingSet ws_;   // n+m: the caller's view (start of the next solve)

  // Constraint data, bounds first then rows.
  Vector lo_;
  Vector up_;
  ByteVector kind_;
  Vector val_;                   // n+m: x, then A x
  Vector tol_lo_, tol_up_;       // n+m: primal_tol (1 + |bound|) (inf for an absent bound)
  Vector cand_;                  // n+m: 1 for a bounded constraint outside the working set, else 0
  Vector reach_;                 // n+m: path_ at which a row's value must be recomputed (screening)
  mutable Vector score_;         // n+m: scaled violations (select_violated_vectorised)
  bool has_equalities_ = false;  // some lower bound equals its upper bound
  Index zero_normals_ = 0;       // constraints whose normal is zero (zero rows of A)

  // Iteration vectors, one meaning each.
  Vector v_;         // n: transformed primal iterate
  Vector w_;         // n: L^-1 (g - eps x_c)
  Vector geff_;      // n: g - eps x_c
  Vector xc_;        // n: proximal centre
  Vector y_;         // n: R^-T e_W (first q entries)
  Vector dual_dir_;  // n: r = R^-1 Q'c, the dual step direction of an addition
  Vector normal_;    // n: the normal +-c_p of the constraint being added
  // Iterative refinement of x (refine_primal) and the KKT residual (stationarity_error).
  Vector refine_res_;   // n: L^-1 ((H + eps I) x + g - N lam)
  Vector refine_rhs_;   // n: R^-T (N' w' - r2) (first q entries)
  Vector refine_step_;  // n: the correction of x
  Vector row_coef_;     // m: coefficients of the active rows in N lam
  Vector hx_;           // n: H x
  Vector aty_;          // n: A' y_rows over the active rows
  Vector kkt_res_;      // n: H x + g + A' y_rows + y_bounds
  Vector diff_;         // n: v - w (compute_primal)
  Vector v_eval_;       // n: v at the last compute_primal (screening)

  int iterations_ = 0;
  Scalar round_{0};           // rounding level of a'x per unit |a|_1: rounding eps_mach |x|_inf
  Scalar tol_boost_{1};       // factor on the violation tolerance (cycle guard), reset per solve
  std::uint64_t wshash_ = 0;  // hash of the working set (XOR of keys)
  std::array<std::uint64_t, Tol::cycle_history> hist_{};  // hashes after the last additions
  bool have_solution_ = false;
  bool residuals_current_ = false;  // result_ x, multipliers, hx_ are those of the iterate
  int refine_steps_ = 1;            // refinement steps per primal iterate
  bool lam_fresh_ = true;           // lam_ = R^-1 R^-T e (not updated along a dual direction)
  bool rows_exact_ = true;          // every row value in val_ is A x of the present x
  Scalar path_{0};                  // length of v's path since the last full A x (screening)
  Index row_best_ = -1;             // most violated recomputed row (screen_row_values; -1: none)
  Scalar row_best_score_{0};        // its scaled violation beyond the tolerance
  bool refine_ = false;             // iterative refinement of x (this solve)
  bool ill_conditioned_ = false;    // refine from the start (condition estimate of H)
  Clock::time_point t_start_{};
};

}  // namespace pathmpc

#include <pathmpc/qp/detail/active_set_impl.hpp>

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::ActiveSetSolver<double>;
extern template class pathmpc::ActiveSetSolver<float>;
#endif
