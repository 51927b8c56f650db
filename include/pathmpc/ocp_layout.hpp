// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file ocp_layout.hpp
/// Where each quantity of the condensed MPC problem sits in the QP: the decision vector, the
/// general rows and the active-set solver's working set (docs/formulation.md §13, "Layout"; §14,
/// "Warm start"). The one owner of these indices: the condenser writes the QP through it, the
/// controller reads the solution and shifts the warm start through it, so a change of the state
/// or input sizes (actuator, longitudinal) changes this file and the condenser only.
///
///     z = (du_0 .. du_{N-1}, eps_steer, eps_corridor)                n = N + 2
///     rows, in groups of N, stage k at group * N + k:                 m = 4 N
///         steer_upper     u_k - eps_steer <= u_max
///         steer_lower     u_k + eps_steer >= -u_max
///         corridor_upper  e_y,k+1 - eps_corr <= ub_k
///         corridor_lower  e_y,k+1 + eps_corr >= lb_k
///     working set: n entries for the bounds of z, then m for the rows (ActiveSetSolver's order).

#include <pathmpc/common.hpp>

#include <stdexcept>
#include <string>

namespace pathmpc {

/// A group of N general rows, one row per stage; the value is the group's position.
enum class RowGroup : Index {
  steer_upper = 0,     ///< u_k - eps_steer <= u_max (soft)
  steer_lower = 1,     ///< u_k + eps_steer >= -u_max (soft)
  corridor_upper = 2,  ///< e_y,k+1 - eps_corridor <= ub_k (soft)
  corridor_lower = 3,  ///< e_y,k+1 + eps_corridor >= lb_k (soft)
};

/// Index arithmetic of the condensed QP for a horizon of N stages. A plain value type: no
/// storage beyond N, every function O(1) except shift_working_set (O(n + m)).
class OcpLayout {
 public:
  static constexpr Index kInputsPerStage = 1;  ///< du_k: the steering increment
  static constexpr Index kSlacks = 2;          ///< eps_steer, eps_corridor
  static constexpr Index kRowGroups = 4;       ///< the RowGroup values

  OcpLayout() = default;
  /// The layout for N = horizon >= 1 stages. @throws std::invalid_argument when horizon < 1.
  explicit OcpLayout(Index horizon) : n_(horizon) {
    if (horizon < 1)
      throw std::invalid_argument("OcpLayout: horizon must be >= 1, got " +
                                  std::to_string(horizon));
  }

  /// N, the number of stages (0 for a default-constructed layout).
  Index horizon() const { return n_; }
  /// n: the inputs of all stages, then the slacks.
  Index num_variables() const { return kInputsPerStage * n_ + kSlacks; }
  /// m: kRowGroups groups of N rows.
  Index num_constraints() const { return kRowGroups * n_; }
  /// n + m: bounds of z first, then the rows (the solver's WorkingSet size).
  Index working_set_size() const { return num_variables() + num_constraints(); }

  /// Index of du_k in z, 0 <= k < N.
  Index increment(Index k) const { return k; }
  /// Index of eps_steer in z.
  Index steer_slack() const { return kInputsPerStage * n_; }
  /// Index of eps_corridor in z.
  Index corridor_slack() const { return kInputsPerStage * n_ + 1; }
  /// Row of stage k (0 <= k < N) in group g.
  Index row(RowGroup g, Index k) const { return static_cast<Index>(g) * n_ + k; }
  /// First row of group g (its N rows are contiguous).
  Index first_row(RowGroup g) const { return row(g, 0); }
  /// Working-set entry of row r (0 <= r < m).
  Index working_set_row(Index r) const { return num_variables() + r; }

  /// The warm start of the next step (docs/formulation.md §14, "Warm start"): every per-stage
  /// entry of `ws` (the bounds of du_k and each group's rows) moved one stage earlier; the last
  /// stage and the slacks keep their own entries. `ws` and `out` have working_set_size() entries
  /// and must not alias. Allocation-free when `out` has that size already.
  template <typename WorkingSet>
  void shift_working_set(const WorkingSet& ws, WorkingSet& out) const {
    eigen_assert(ws.size() == working_set_size() && &ws != &out);
    out = ws;
    for (Index k = 0; k + 1 < n_; ++k) out(increment(k)) = ws(increment(k + 1));
    for (Index g = 0; g < kRowGroups; ++g) {
      const RowGroup group = static_cast<RowGroup>(g);
      for (Index k = 0; k + 1 < n_; ++k)
        out(working_set_row(row(group, k))) = ws(working_set_row(row(group, k + 1)));
    }
  }

 private:
  Index n_{0};
};

}  // namespace pathmpc
