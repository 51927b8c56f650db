// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/instances_abi.hpp
/// With the compiled instances (CMake target `pathmpc::instances`, docs/integration.md): refuses
/// to compile a file whose Eigen lays out or allocates matrices differently from the instances'
/// objects. The vector instruction set (`-march`), the `EIGEN_MAX_ALIGN_BYTES` and
/// `EIGEN_MAX_STATIC_ALIGN_BYTES` macros and a sanitizer decide these settings; code that
/// disagrees would link but pass objects of another layout, or free memory with another
/// allocator. The target records its own values as `PATHMPC_INSTANCES_EIGEN_*` definitions
/// (cmake/pathmpcEigenAbi.cmake); without them nothing is checked.

#include <Eigen/Core>

#if defined(PATHMPC_EXTERN_TEMPLATES) && defined(PATHMPC_INSTANCES_EIGEN_MAX_ALIGN_BYTES)
static_assert(EIGEN_MAX_ALIGN_BYTES == PATHMPC_INSTANCES_EIGEN_MAX_ALIGN_BYTES &&
                  EIGEN_MAX_STATIC_ALIGN_BYTES == PATHMPC_INSTANCES_EIGEN_MAX_STATIC_ALIGN_BYTES &&
                  EIGEN_DEFAULT_ALIGN_BYTES == PATHMPC_INSTANCES_EIGEN_DEFAULT_ALIGN_BYTES,
              "pathmpc::instances were compiled with another Eigen alignment than this file: "
              "compile it with the -march and EIGEN_MAX_ALIGN_BYTES / EIGEN_MAX_STATIC_ALIGN_BYTES "
              "of the instances (the PATHMPC_INSTANCES_EIGEN_* definitions), or use "
              "pathmpc::pathmpc (header-only) instead");
static_assert(EIGEN_MALLOC_ALREADY_ALIGNED == PATHMPC_INSTANCES_EIGEN_MALLOC_ALREADY_ALIGNED,
              "pathmpc::instances allocate Eigen's memory another way than this file (a sanitizer "
              "in one of the two, or another -march): build both with the same options, or use "
              "pathmpc::pathmpc (header-only) instead");
#endif
