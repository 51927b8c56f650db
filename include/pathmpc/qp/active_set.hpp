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
/// triangular); adding a constraint costs O(n q) (classical Gram–Schmidt, reorthogonalised when
/// needed), removing one O(n q) Givens rotations; nothing is refactorised in the iteration. Each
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
/// refinement and then widens the violation tolerance tenfold, at most 1000-fold, for the rest of
/// that solve (the result still reports the true residuals). A dependent constraint is declared
/// infeasible only after refinement has confirmed its violation.
///
/// Iterations (QpResult::iterations) count working-set changes: additions plus removals, the
/// removals that make a warm-start working set dual feasible included; factorising a warm-start
/// working set is not counted.
///
/// Cost: no allocation and no exception in solve(); all workspace is sized by the constructor or
/// reserve() (about n (2n + m) scalars plus the (n+m) x n normals). Per iteration O(n m) for the
/// constraint values A x and O(n q) for the factors; a new H costs O(n^3 / 3) for the Cholesky
/// factor and O(n^2 (n + m)) for the transformed normals, a new A (H kept) O(n^2 m).

#include <pathmpc/common.hpp>
#include <pathmpc/qp/problem.hpp>
#include <pathmpc/qp/result.hpp>
#include <pathmpc/qp/settings.hpp>

#include <array>
#include <chrono>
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
  /// kQpUpdateHessian the Cholesky factor of H is kept, without kQpUpdateConstraints (and H kept)
  /// the transformed constraint normals are kept too. g and the bounds are read (and checked) at
  /// every solve, whatever kQpUpdateGradient / kQpUpdateBounds say. The first solve after
  /// reserve() always factorises. A mask that claims H or A unchanged when they did change gives
  /// wrong results.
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
  Index num_active() const { return q_; }
  /// The proximal weight eps of the last solve (0 when H was positive definite).
  Scalar prox_weight() const { return psd_ ? eps_ : Scalar(0); }

 private:
  using Clock = std::chrono::steady_clock;
  using IndexVector = Eigen::Matrix<Index, Eigen::Dynamic, 1>;
  using ByteVector = Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>;

  enum : std::uint8_t { kHasLower = 1, kHasUpper = 2, kEquality = 4 };

  QpStatus check_input(const QpProblem<Scalar>& qp, std::uint32_t mask) const;
  QpStatus factorize(const MatrixX<Scalar>& H);
  bool cholesky(const MatrixX<Scalar>& H, Scalar shift, Scalar min_pivot);
  void compute_normals(const MatrixX<Scalar>& A);
  QpStatus classify_constraints();
  void load_working_set();
  bool append_if_independent(Index j, int sigma);
  QpStatus solve_prox(const QpProblem<Scalar>& qp);
  QpStatus solve_inner(const QpProblem<Scalar>& qp);
  void set_gradient(const VectorX<Scalar>& g);
  Scalar rhs_of(Index j, int sigma) const;
  bool restore_dual_feasibility(bool y_current = false);
  void compute_primal(const QpProblem<Scalar>& qp);
  Index select_violated(int& sigma, Scalar& scaled_slack, Scalar& scaled_noise);
  enum class AddResult { added, infeasible, retry };
  AddResult add_constraint(Index p, int sigma, Scalar scaled_slack);
  Scalar project(Index p, int sigma);
  void drop(Index k);
  void finish(const QpProblem<Scalar>& qp, QpStatus status);
  Scalar stationarity_error(const QpProblem<Scalar>& qp);
  QpStatus switch_to_prox(const QpProblem<Scalar>& qp);
  bool out_of_time() const;

  QpSettings<Scalar> settings_{};
  QpResult<Scalar> result_{};
  Index n_ = 0;
  Index m_ = 0;

  // Factorisation of H + eps I and the transformed constraint normals.
  Matrix L_;           // n x n, lower triangle: Cholesky factor of H + eps I
  Matrix Kt_;          // (n+m) x n: row j = (L^-1 a_j / nu_j)', the normal c_j
  Vector inv_nu_;      // n+m: 1 / |L^-1 a_j| (0 for a zero row)
  Vector anorm1_;      // n+m: |a_j|_1 (1 for a bound)
  Scalar eps_{0};      // proximal weight in L_
  Scalar h_scale_{0};  // max(max_i H_ii, 1)
  bool psd_ = false;   // H only semidefinite: proximal outer loop
  bool factor_valid_ = false;
  bool normals_valid_ = false;

  // Working set and its factorisation C_W = Q R.
  Matrix Q_;  // n x n, first q_ columns used
  Matrix R_;  // n x n, upper-left q_ x q_ used
  Index q_ = 0;
  IndexVector widx_;  // n: constraint index of each working-set position
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> wsig_;  // n: +1 lower side, -1 upper side
  Vector lam_;      // n: scaled multipliers (>= 0 for inequalities)
  Vector ew_;       // n: scaled right-hand sides e_j of the working set
  WorkingSet act_;  // n+m: the working set that Q, R represent
  WorkingSet ws_;   // n+m: the caller's view (start of the next solve)

  // Constraint data, bounds first then rows.
  Vector lo_;
  Vector up_;
  ByteVector kind_;
  Vector val_;                   // n+m: x, then A x
  Vector tol_lo_, tol_up_;       // n+m: primal_tol (1 + |bound|) (inf for an absent bound)
  Vector cand_;                  // n+m: 1 for a bounded constraint outside the working set, else 0
  Vector score_;                 // n+m: scaled violations (select_violated)
  bool has_equalities_ = false;  // some lower bound equals its upper bound
  bool stalled_ = false;         // solve_inner gave up cycling (iteration_limit before the limit)

  // Iteration vectors.
  Vector v_;     // transformed primal iterate
  Vector w_;     // L^-1 (g - eps x_c)
  Vector geff_;  // g - eps x_c
  Vector xc_;    // proximal centre
  Vector y_;     // R^-T e_W
  Vector h_;     // Q' c
  Vector z_;     // c - Q Q' c
  Vector r_;     // R^-1 h
  Vector c_;     // current normal
  Vector tmp_;
  Vector hx_;
  Vector ymul_;  // m: row coefficients of the refinement

  int iterations_ = 0;
  Scalar noise_slack_{0};  // scaled slack of the constraint being added that counts as noise
  Scalar round_{0};
  Scalar tol_boost_{1};
  std::uint64_t wshash_ = 0;  // hash of the working set (XOR of keys)
  std::array<std::uint64_t, 32>
      hist_{};  // hashes after the last additions  // factor on the violation tolerance (stall
                // guard), reset per solve  // rounding level of a'x per unit |a|_1: 16 eps |x|_inf
  bool have_solution_ = false;
  bool residuals_current_ = false;  // result_ x, multipliers, hx_ are those of the iterate
  int refine_steps_ = 1;            // refinement steps per primal iterate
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
