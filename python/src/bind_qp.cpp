// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// The QP solver on dense numpy problems, and the QPS reader and writer (docs/python.md, "QP").

#include "bind_common.hpp"

#include <pathmpc/qp.hpp>
#include <pathmpc/qp/qps.hpp>

#include <fstream>
#include <sstream>

namespace pathmpc {
namespace python {

namespace {

using Problem = QpProblem<Real>;
using Solver = ActiveSetSolver<Real>;
using WorkingSet = Solver::WorkingSet;

/// A solve's result with the working set it ended with (the next solve's warm start).
struct QpSolution : QpResult<Real> {
  WorkingSet working_set;
};

std::string shape(Index r, Index c) {
  return "(" + std::to_string(r) + ", " + std::to_string(c) + ")";
}

void require_size(Index got, Index want, const char* what) {
  if (got != want)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(want) +
                          " entries, got " + std::to_string(got));
}

void require_ordered(const VectorX<Real>& lo, const VectorX<Real>& up, const char* lo_name,
                     const char* up_name) {
  for (Index i = 0; i < lo.size(); ++i) {
    if (std::isnan(lo(i)) || std::isnan(up(i)))
      throw py::value_error(std::string(std::isnan(lo(i)) ? lo_name : up_name) + "[" +
                            std::to_string(i) + "] is NaN (use -inf / inf for no bound)");
    if (lo(i) > up(i))
      throw py::value_error(std::string(lo_name) + "[" + std::to_string(i) +
                            "] = " + std::to_string(lo(i)) + " > " + up_name + "[" +
                            std::to_string(i) + "] = " + std::to_string(up(i)));
  }
}

/// ValueError for what the C++ solver would only report as invalid_input: wrong shapes, NaN or
/// Inf in H, g or A, a NaN bound, lower > upper, an asymmetric H.
void check_problem(const Problem& qp) {
  const Index n = qp.H.rows();
  if (qp.H.cols() != n)
    throw py::value_error("H: expected a square array, got " + shape(n, qp.H.cols()));
  require_size(qp.g.size(), n, "g");
  if (qp.A.cols() != n)
    throw py::value_error("A: expected " + std::to_string(n) + " columns, got " +
                          shape(qp.A.rows(), qp.A.cols()));
  const Index m = qp.A.rows();
  require_size(qp.lb.size(), n, "lb");
  require_size(qp.ub.size(), n, "ub");
  require_size(qp.lbA.size(), m, "lbA");
  require_size(qp.ubA.size(), m, "ubA");
  require_finite(qp.H, "H");
  require_finite(qp.g, "g");
  require_finite(qp.A, "A");
  const Real scale = n > 0 ? qp.H.cwiseAbs().maxCoeff() : Real(0);
  if (n > 0 && (qp.H - qp.H.transpose()).cwiseAbs().maxCoeff() > Real(1e-12) * (Real(1) + scale))
    throw py::value_error("H: must be symmetric (both triangles stored)");
  if (!std::isfinite(qp.objective_constant))
    throw py::value_error("objective_constant: must be finite");
  require_ordered(qp.lb, qp.ub, "lb", "ub");
  require_ordered(qp.lbA, qp.ubA, "lbA", "ubA");
}

VectorX<Real> or_constant(const std::optional<VectorX<Real>>& v, Index n, Real value) {
  return v ? *v : VectorX<Real>::Constant(n, value);
}

Problem make_problem(const MatrixX<Real>& H, const VectorX<Real>& g,
                     const std::optional<MatrixX<Real>>& A, const std::optional<VectorX<Real>>& lb,
                     const std::optional<VectorX<Real>>& ub,
                     const std::optional<VectorX<Real>>& lbA,
                     const std::optional<VectorX<Real>>& ubA, Real objective_constant) {
  Problem qp;
  qp.H = H;
  qp.g = g;
  const Index n = H.rows();
  qp.A = A ? *A : MatrixX<Real>(0, n);
  const Index m = qp.A.rows();
  qp.lb = or_constant(lb, n, -infinity<Real>());
  qp.ub = or_constant(ub, n, infinity<Real>());
  qp.lbA = or_constant(lbA, m, -infinity<Real>());
  qp.ubA = or_constant(ubA, m, infinity<Real>());
  qp.objective_constant = objective_constant;
  check_problem(qp);
  return qp;
}

QpSolution solve_with(Solver& solver, const Problem& qp, std::uint32_t mask) {
  check_problem(qp);
  if (qp.num_variables() != solver.num_variables() ||
      qp.num_constraints() != solver.num_constraints())
    throw py::value_error("QpSolver: the problem has n = " + std::to_string(qp.num_variables()) +
                          ", m = " + std::to_string(qp.num_constraints()) + "; the solver " +
                          std::to_string(solver.num_variables()) + ", " +
                          std::to_string(solver.num_constraints()));
  QpSolution s;
  static_cast<QpResult<Real>&>(s) = solver.solve(qp, mask);
  s.working_set = solver.working_set();
  return s;
}

/// A working set from Python: n + m entries, each -1, 0 or +1 (any numeric array; 0.5 or 300
/// is an error, not a silent cast to int8).
WorkingSet working_set_from(const Eigen::Ref<const VectorX<Real>>& values, Index size) {
  require_size(values.size(), size, "working_set");
  WorkingSet ws(size);
  for (Index i = 0; i < size; ++i) {
    const Real v = values(i);
    if (!(v == -1 || v == 0 || v == 1))
      throw py::value_error("working_set[" + std::to_string(i) + "] = " + std::to_string(v) +
                            ": must be -1 (at the lower bound), 0 or +1 (at the upper)");
    ws(i) = static_cast<std::int8_t>(v);
  }
  return ws;
}

void set_working_set(Solver& solver, const Eigen::Ref<const VectorX<Real>>& values) {
  solver.set_working_set(
      working_set_from(values, solver.num_variables() + solver.num_constraints()));
}

/// A copy of the member: a view would dangle once the member is reassigned (and reallocated).
template <typename M>
auto getter(M Problem::*member) {
  return [member](const Problem& p) { return M(p.*member); };
}
template <typename M>
auto setter(M Problem::*member) {
  return [member](Problem& p, const M& value) { p.*member = value; };
}

void bind_problem(py::module_& m) {
  py::class_<Problem>(m, "QpProblem",
                      "min 1/2 x'Hx + g'x s.t. lb <= x <= ub, lbA <= A x <= ubA (dense).")
      .def(py::init(&make_problem), "H"_a, "g"_a, "A"_a = py::none(), "lb"_a = py::none(),
           "ub"_a = py::none(), "lbA"_a = py::none(), "ubA"_a = py::none(),
           "objective_constant"_a = 0.0,
           "Missing bounds are -inf / inf. Raises ValueError for bad shapes, NaN, asymmetric H.")
      .def_property("H", getter(&Problem::H), setter(&Problem::H))
      .def_property("g", getter(&Problem::g), setter(&Problem::g))
      .def_property("A", getter(&Problem::A), setter(&Problem::A))
      .def_property("lb", getter(&Problem::lb), setter(&Problem::lb))
      .def_property("ub", getter(&Problem::ub), setter(&Problem::ub))
      .def_property("lbA", getter(&Problem::lbA), setter(&Problem::lbA))
      .def_property("ubA", getter(&Problem::ubA), setter(&Problem::ubA))
      .def_readwrite("objective_constant", &Problem::objective_constant)
      .def_property_readonly("n", &Problem::num_variables)
      .def_property_readonly("m", &Problem::num_constraints)
      .def("__repr__", [](const Problem& p) {
        return "QpProblem(n=" + std::to_string(p.num_variables()) +
               ", m=" + std::to_string(p.num_constraints()) + ")";
      });
}

void bind_solution(py::module_& m) {
  py::class_<QpSolution>(m, "QpResult", "Result of a QP solve.")
      .def_readonly("status", &QpSolution::status)
      .def_readonly("x", &QpSolution::x, "(n,) solution (or last iterate when not optimal)")
      .def_readonly("y_rows", &QpSolution::y_rows, "(m,) multipliers of lbA <= A x <= ubA")
      .def_readonly("y_bounds", &QpSolution::y_bounds, "(n,) multipliers of lb <= x <= ub")
      .def_readonly("objective", &QpSolution::objective)
      .def_readonly("iterations", &QpSolution::iterations)
      .def_readonly("prox_iterations", &QpSolution::prox_iterations)
      .def_readonly("primal_residual", &QpSolution::primal_residual)
      .def_readonly("dual_residual", &QpSolution::dual_residual)
      .def_readonly("solve_time_us", &QpSolution::solve_time_us)
      .def_readonly("working_set", &QpSolution::working_set,
                    "(n + m,) int8: -1 at lower, +1 at upper, 0 inactive (bounds first)")
      .def_property_readonly("usable", [](const QpSolution& s) { return usable(s.status); })
      .def("__repr__", [](const QpSolution& s) {
        return "QpResult(status=" + std::string(to_string(s.status)) +
               ", objective=" + std::to_string(s.objective) +
               ", iterations=" + std::to_string(s.iterations) + ")";
      });
}

void bind_solver(py::module_& m) {
  m.attr("UPDATE_NONE") = std::uint32_t(kQpUpdateNone);
  m.attr("UPDATE_HESSIAN") = std::uint32_t(kQpUpdateHessian);
  m.attr("UPDATE_GRADIENT") = std::uint32_t(kQpUpdateGradient);
  m.attr("UPDATE_CONSTRAINTS") = std::uint32_t(kQpUpdateConstraints);
  m.attr("UPDATE_BOUNDS") = std::uint32_t(kQpUpdateBounds);
  m.attr("UPDATE_ALL") = std::uint32_t(kQpUpdateAll);
  py::class_<Solver>(m, "QpSolver",
                     "The dense dual active-set solver, warm-started from its last working set.")
      .def(py::init([](Index n, Index m, const QpSettings<Real>& s) {
             if (n < 0 || m < 0) throw py::value_error("QpSolver: n and m must be >= 0");
             return new Solver(n, m, s);
           }),
           "n"_a, "m"_a, "settings"_a = QpSettings<Real>{})
      .def("solve", &solve_with, "problem"_a, "update_mask"_a = std::uint32_t(kQpUpdateAll),
           "Solves; update_mask (UPDATE_* bits) says what changed since the last solve.")
      .def_property(
          "working_set", [](const Solver& s) { return WorkingSet(s.working_set()); },
          &set_working_set, "A copy of the working set the next solve starts from.")
      .def("clear_working_set", &Solver::clear_working_set, "The next solve starts cold.")
      .def_property(
          "settings", [](const Solver& s) { return s.settings(); }, &Solver::set_settings,
          "A copy of the settings; assign a QpSettings to change them.")
      .def_property_readonly("n", &Solver::num_variables)
      .def_property_readonly("m", &Solver::num_constraints);

  m.def(
      "solve_qp",
      [](const MatrixX<Real>& H, const VectorX<Real>& g, const std::optional<MatrixX<Real>>& A,
         const std::optional<VectorX<Real>>& lb, const std::optional<VectorX<Real>>& ub,
         const std::optional<VectorX<Real>>& lbA, const std::optional<VectorX<Real>>& ubA,
         const QpSettings<Real>& settings, const std::optional<VectorX<Real>>& working_set) {
        const Problem qp = make_problem(H, g, A, lb, ub, lbA, ubA, Real(0));
        Solver solver(qp.num_variables(), qp.num_constraints(), settings);
        if (working_set) set_working_set(solver, *working_set);
        return solve_with(solver, qp, kQpUpdateAll);
      },
      "H"_a, "g"_a, "A"_a = py::none(), "lb"_a = py::none(), "ub"_a = py::none(),
      "lbA"_a = py::none(), "ubA"_a = py::none(), "settings"_a = QpSettings<Real>{},
      "working_set"_a = py::none(),
      "Solves one dense QP (optionally warm-started from a working set, e.g. a previous "
      "result's). Infeasible and nonconvex problems are statuses; bad input raises ValueError.");
}

void bind_qps(py::module_& m) {
  py::class_<QpsData>(m, "QpsData", "A QP read from a QPS file, with its names.")
      .def_readonly("name", &QpsData::name)
      .def_readonly("problem", &QpsData::problem)
      .def_readonly("variable_names", &QpsData::variable_names)
      .def_readonly("row_names", &QpsData::row_names);
  m.def(
      "read_qps",
      [](const std::string& file) {
        if (!std::ifstream(file)) throw py::value_error("cannot open QPS file '" + file + "'");
        try {
          return read_qps_file(file);
        } catch (const std::runtime_error& e) {  // QpsError: malformed input
          throw py::value_error(file + ": " + e.what());
        }
      },
      "file"_a, "Reads a (free or fixed format) QPS file. Raises ValueError when malformed.");
  m.def(
      "write_qps",
      [](const std::string& file, const Problem& qp, const std::string& name) {
        check_problem(qp);
        std::ofstream out(file);
        if (!out) throw py::value_error("cannot write QPS file '" + file + "'");
        write_qps(out, qp, name);
        if (!out) throw py::value_error("write error on '" + file + "'");
      },
      "file"_a, "problem"_a, "name"_a = "QP",
      "Writes the problem in free QPS format; read_qps gives back the same numbers exactly.");
}

}  // namespace

void bind_qp(py::module_& m) {
  bind_problem(m);
  bind_solution(m);
  bind_solver(m);
  bind_qps(m);
}

}  // namespace python
}  // namespace pathmpc
