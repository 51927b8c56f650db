// qp_solve: solves QPS files with pathmpc::ActiveSetSolver<double> and prints JSON.
//
//   qp_solve FILE.qps [--repeat N]
//       One QP (cold; with --repeat the median time of N cold solves). Last line of stdout:
//       {"name":..,"status":..,"objective":..,"iterations":..,"n":..,"m":..,"solve_time_us":..,
//        "primal_residual":..,"dual_residual":..}
//   qp_solve --sequence DIR [--repeat N]
//       DIR/step_*.qps in name order, solved in order with warm start (each from the previous
//       solve's working set, the Hessian factorisation kept when H is identical to the previous
//       one), the whole sequence N times (each repetition starts cold). Last line of stdout: JSON
//       with per-QP median / p90 / max solve time and iterations, and overall medians.
//
//   --max-dense-gb X: refuse QPs whose dense H and A need more than X GB (default 2 GiB, the
//       reader's QpsReadLimits), with exit 2, before allocating them.
//
// Exit codes: 0 every solve optimal, 1 some solve not optimal (JSON still printed), 2 bad usage or
// an unreadable / malformed file (message on stderr, naming the line).
#include "qp_sequence.hpp"

#include <pathmpc/qp.hpp>
#include <pathmpc/sim/metrics.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using Solver = pathmpc::ActiveSetSolver<double>;

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

int usage() {
  std::fprintf(stderr,
               "usage: qp_solve FILE.qps [--repeat N] [--max-dense-gb X]\n"
               "       qp_solve --sequence DIR [--repeat N] [--max-dense-gb X]\n");
  return 2;
}

pathmpc::QpsReadLimits g_limits;  // set once from the command line

int solve_one(const std::string& path, int repeat) {
  pathmpc::QpsData data;
  try {
    data = pathmpc::read_qps_file(path, g_limits);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qp_solve: %s: %s\n", path.c_str(), e.what());
    return 2;
  }
  const auto& qp = data.problem;
  Solver solver(qp.num_variables(), qp.num_constraints());
  std::vector<double> times;
  for (int r = 0; r < repeat; ++r) {
    solver.clear_working_set();
    times.push_back(solver.solve(qp).solve_time_us);
  }
  const auto& res = solver.result();
  const char* status = pathmpc::to_string(res.status);
  std::printf("%s: n %ld, m %ld, %s, objective %.10g, %d iterations, %.1f us\n", data.name.c_str(),
              static_cast<long>(qp.num_variables()), static_cast<long>(qp.num_constraints()),
              status, res.objective, res.iterations, pathmpc::sim::percentile(times, 0.5));
  std::printf(
      "{\"name\":%s,\"status\":\"%s\",\"objective\":%s,\"iterations\":%d,\"n\":%ld,\"m\":%ld,"
      "\"solve_time_us\":%s,\"primal_residual\":%s,\"dual_residual\":%s}\n",
      json_string(data.name).c_str(), status, json_number(res.objective).c_str(), res.iterations,
      static_cast<long>(qp.num_variables()), static_cast<long>(qp.num_constraints()),
      json_number(pathmpc::sim::percentile(times, 0.5)).c_str(),
      json_number(res.primal_residual).c_str(), json_number(res.dual_residual).c_str());
  return res.status == pathmpc::QpStatus::optimal ? 0 : 1;
}

int solve_sequence(const std::string& dir, int repeat) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  try {
    files = pathmpc_bench::qp_sequence_files(dir);
  } catch (const fs::filesystem_error& e) {
    std::fprintf(stderr, "qp_solve: cannot read directory '%s': %s\n", dir.c_str(),
                 e.code().message().c_str());
    return 2;
  }
  if (files.empty()) {
    std::fprintf(stderr, "qp_solve: no step_*.qps files in '%s'\n", dir.c_str());
    return 2;
  }
  std::vector<pathmpc::QpsData> qps;
  for (const auto& f : files) {
    try {
      qps.push_back(pathmpc::read_qps_file(f, g_limits));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "qp_solve: %s: %s\n", f.c_str(), e.what());
      return 2;
    }
  }
  const std::size_t count = qps.size();
  std::vector<std::vector<double>> times(count), iterations(count);
  std::vector<pathmpc::QpStatus> status(count, pathmpc::QpStatus::optimal);
  std::vector<double> objective(count, 0.0);
  Solver solver;
  for (int r = 0; r < repeat; ++r) {
    const pathmpc::QpProblem<double>* prev = nullptr;
    for (std::size_t k = 0; k < count; ++k) {
      const auto& qp = qps[k].problem;
      const std::uint32_t mask = pathmpc_bench::qp_sequence_update_mask(prev, qp);
      if (!prev || prev->num_variables() != qp.num_variables() ||
          prev->num_constraints() != qp.num_constraints())
        solver.reserve(qp.num_variables(), qp.num_constraints());  // cold, new sizes
      if (k == 0) solver.clear_working_set();
      const auto& res = solver.solve(qp, mask);
      times[k].push_back(res.solve_time_us);
      iterations[k].push_back(res.iterations);
      status[k] = res.status;
      objective[k] = res.objective;
      prev = &qp;
    }
  }
  std::vector<double> all_times, all_iterations;
  int not_optimal = 0;
  std::string per_qp;
  for (std::size_t k = 0; k < count; ++k) {
    all_times.insert(all_times.end(), times[k].begin(), times[k].end());
    all_iterations.insert(all_iterations.end(), iterations[k].begin(), iterations[k].end());
    not_optimal += status[k] != pathmpc::QpStatus::optimal;
    const std::string name = fs::path(files[k]).stem().string();
    per_qp +=
        std::string(k ? "," : "") + "{\"name\":" + json_string(name) + ",\"status\":\"" +
        pathmpc::to_string(status[k]) + "\",\"objective\":" + json_number(objective[k]) +
        ",\"iterations_median\":" + json_number(pathmpc::sim::percentile(iterations[k], 0.5)) +
        ",\"iterations_p90\":" + json_number(pathmpc::sim::percentile(iterations[k], 0.9)) +
        ",\"iterations_max\":" + json_number(pathmpc::sim::percentile(iterations[k], 1.0)) +
        ",\"solve_time_us_median\":" + json_number(pathmpc::sim::percentile(times[k], 0.5)) +
        ",\"solve_time_us_p90\":" + json_number(pathmpc::sim::percentile(times[k], 0.9)) +
        ",\"solve_time_us_max\":" + json_number(pathmpc::sim::percentile(times[k], 1.0)) + "}";
  }
  std::printf(
      "%zu QPs x %d: median %.2f us, p90 %.2f us, max %.2f us, median %.0f iterations, "
      "%d not optimal\n",
      count, repeat, pathmpc::sim::percentile(all_times, 0.5),
      pathmpc::sim::percentile(all_times, 0.9), pathmpc::sim::percentile(all_times, 1.0),
      pathmpc::sim::percentile(all_iterations, 0.5), not_optimal);
  std::printf(
      "{\"sequence\":%s,\"count\":%zu,\"repeat\":%d,\"not_optimal\":%d,"
      "\"median_solve_time_us\":%s,\"p90_solve_time_us\":%s,\"max_solve_time_us\":%s,"
      "\"median_iterations\":%s,\"max_iterations\":%s,\"qps\":[%s]}\n",
      json_string(dir).c_str(), count, repeat, not_optimal,
      json_number(pathmpc::sim::percentile(all_times, 0.5)).c_str(),
      json_number(pathmpc::sim::percentile(all_times, 0.9)).c_str(),
      json_number(pathmpc::sim::percentile(all_times, 1.0)).c_str(),
      json_number(pathmpc::sim::percentile(all_iterations, 0.5)).c_str(),
      json_number(pathmpc::sim::percentile(all_iterations, 1.0)).c_str(), per_qp.c_str());
  return not_optimal == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string file, dir;
  int repeat = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sequence" && i + 1 < argc) {
      dir = argv[++i];
    } else if (a == "--repeat" && i + 1 < argc) {
      char* end = nullptr;
      const long r = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || r < 1 || r > 1000000) return usage();
      repeat = static_cast<int>(r);
    } else if (a == "--max-dense-gb" && i + 1 < argc) {
      char* end = nullptr;
      const double gb = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(gb > 0 && gb < 1e6)) return usage();
      g_limits.max_dense_bytes = gb * 1e9;
    } else if (!a.empty() && a[0] != '-' && file.empty()) {
      file = a;
    } else {
      return usage();
    }
  }
  if (file.empty() == dir.empty()) return usage();
  return dir.empty() ? solve_one(file, repeat) : solve_sequence(dir, repeat);
}
