// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file python/src/in_use.hpp
/// The controller and the plant as Python holds them: with a flag that a run holds while it has
/// released the GIL. The C++ objects are not thread-safe; without the flag another Python thread
/// could step the controller in the middle of run_closed_loop() and get (and cause) garbage. With
/// it, such a call raises RuntimeError.

#include "bind_common.hpp"

#include <pathmpc/controller.hpp>
#include <pathmpc/sim/plant.hpp>

#include <atomic>

namespace pathmpc {
namespace python {

/// Set while a run without the GIL uses the object.
class UseFlag {
 public:
  UseFlag() = default;
  UseFlag(const UseFlag&) {}  // a copy is not in use
  UseFlag& operator=(const UseFlag&) { return *this; }

  /// Raises RuntimeError when a run uses the object (call with the GIL held).
  void require_idle(const char* what) const {
    if (busy_.load())
      throw std::runtime_error(std::string(what) + " is in use by a run in another thread");
  }

 private:
  friend class RunLock;
  std::atomic<bool> busy_{false};
};

/// Holds an object's flag for the duration of a run; RuntimeError when another run holds it.
class RunLock {
 public:
  RunLock(UseFlag& flag, const char* what) : flag_(flag) {
    if (flag_.busy_.exchange(true))
      throw std::runtime_error(std::string(what) + " is in use by a run in another thread");
  }
  ~RunLock() { flag_.busy_.store(false); }
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  UseFlag& flag_;
};

/// MpcController<double> with its flag (bound as pathmpc.MpcController).
struct PyController : MpcController<Real>, UseFlag {
  using MpcController<Real>::MpcController;
};

/// sim::Plant<double> with its flag (bound as pathmpc.Plant).
struct PyPlant : sim::Plant<Real>, UseFlag {
  using sim::Plant<Real>::Plant;
};

}  // namespace python
}  // namespace pathmpc
