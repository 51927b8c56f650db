// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file instantiate.hpp
/// Optional faster builds for projects with many translation units: compile the controller and
/// its parts once instead of in every file that uses them.
///
/// 1. Define `PATHMPC_EXTERN_TEMPLATES` for the whole project (e.g.
///    `target_compile_definitions(app PRIVATE PATHMPC_EXTERN_TEMPLATES)`). Every pathmpc header
///    then declares its class templates for `float` and `double` `extern template`, so no file
///    instantiates them.
/// 2. In exactly one .cpp of the project:
///    @code
///    #include <pathmpc/instantiate.hpp>
///    PATHMPC_INSTANTIATE(double)
///    PATHMPC_INSTANTIATE(float)   // if float is used
///    @endcode
///    (one scalar per file compiles them in parallel). The code is the same as header-only use;
///    only where it is compiled changes. Without the macro pathmpc stays header-only.

#include <pathmpc/pathmpc.hpp>

/// Explicit instantiation definitions of pathmpc's heavy class templates for `Scalar`.
#define PATHMPC_INSTANTIATE(Scalar)                    \
  template class pathmpc::ReferencePath<Scalar>;       \
  template class pathmpc::FrenetProjector<Scalar>;     \
  template class pathmpc::CorridorPlanner<Scalar>;     \
  template class pathmpc::Condenser<Scalar>;           \
  template class pathmpc::ActiveSetSolver<Scalar>;     \
  template class pathmpc::LongitudinalPlanner<Scalar>; \
  template class pathmpc::MpcController<Scalar>;
