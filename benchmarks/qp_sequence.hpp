// A dumped QP sequence (`bench_closed_loop --dump-qps DIR`: DIR/step_0000.qps, ...), shared by
// qp_solve --sequence and the peer comparison (peers/compare_daqp.cpp).
#pragma once

#include <pathmpc/qp/problem.hpp>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace pathmpc_bench {

/// DIR/step_*.qps in name order (the order they were solved in).
/// @throws std::filesystem::filesystem_error when DIR cannot be read.
inline std::vector<std::string> qp_sequence_files(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind("step_", 0) == 0 && name.size() > 4 &&
        name.substr(name.size() - 4) == ".qps")
      files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// The QpUpdate mask of qp after prev (nullptr: the first QP, kQpUpdateAll): g and the bounds
/// always, H and A when they differ from prev's, everything when the sizes differ.
inline std::uint32_t qp_sequence_update_mask(const pathmpc::QpProblem<double>* prev,
                                             const pathmpc::QpProblem<double>& qp) {
  if (prev == nullptr || prev->num_variables() != qp.num_variables() ||
      prev->num_constraints() != qp.num_constraints())
    return pathmpc::kQpUpdateAll;
  std::uint32_t mask = pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds;
  if (prev->H != qp.H) mask |= pathmpc::kQpUpdateHessian;
  if (prev->A != qp.A) mask |= pathmpc::kQpUpdateConstraints;
  return mask;
}

}  // namespace pathmpc_bench
