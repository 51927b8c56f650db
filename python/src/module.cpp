// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// The extension module pathmpc._core; python/pathmpc/__init__.py re-exports it (docs/python.md).

#include "bind_common.hpp"

#include <pathmpc/version.hpp>

PYBIND11_MODULE(_core, m) {
  using namespace pathmpc::python;
  m.doc() =
      "pathmpc: Model Predictive Control for car-like vehicles (path tracking, obstacle "
      "avoidance, longitudinal control), its closed-loop simulator, scenario files, the "
      "Monte Carlo tool and the QP solver. Double precision; SI units, radians.";
  m.attr("__version__") = pathmpc::kVersionString;
  // pybind11 looks numpy's C API up once, in a function-local static: done first from two threads
  // (run_scenario in a thread pool, say) the second waits on the static's guard while holding the
  // GIL that the first needs to finish importing numpy, a deadlock. So it is done here, at import.
  pybind11::module_::import("numpy");
  static_cast<void>(pybind11::array_t<double>(0));
  bind_settings(m);
  bind_path(m);
  bind_controller(m);
  bind_sim(m);
  bind_tools(m);
  bind_qp(m);
}
