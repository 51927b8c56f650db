// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// The extension module pathmpc._core; python/pathmpc/__init__.py re-exports it (docs/python.md).

#include "bind_common.hpp"

#include <pathmpc/version.hpp>

namespace {

// The tp_new every pybind11 class inherits (pybind11_object_new): it allocates the C++ object's
// memory but constructs nothing, which __init__ does. `Cls.__new__(Cls)` called it directly and
// gave an object whose methods read that unconstructed memory (MpcController.step() crashed).
newfunc base_new = nullptr;

// The bound classes' own tp_new: the same allocation. Being a different function from the base's
// is what makes CPython refuse `Cls.__new__(Cls)` and `object.__new__(Cls)` with TypeError ("is
// not safe, use Cls.__new__()": tp_new_wrapper requires the base's tp_new to be the class's),
// while `Cls(...)` calls it and then __init__.
PyObject* constructed_new(PyTypeObject* type, PyObject* args, PyObject* kwargs) {
  return base_new(type, args, kwargs);
}

// Gives every pybind11 class of the module (enums included) constructed_new.
void refuse_bare_new(pybind11::module_& m) {
  for (const auto item : pybind11::reinterpret_borrow<pybind11::dict>(m.attr("__dict__"))) {
    PyObject* obj = item.second.ptr();
    if (!PyType_Check(obj)) continue;
    auto* type = reinterpret_cast<PyTypeObject*>(obj);
    if (pybind11::detail::get_type_info(type) == nullptr) continue;
    if (base_new == nullptr) base_new = type->tp_new;
    if (type->tp_new == base_new) type->tp_new = constructed_new;
  }
}

}  // namespace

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
  refuse_bare_new(m);
}
