// pathmpc against DAQP on identical QP sequences: both solvers replay the QPs that
// `bench_closed_loop --dump-qps DIR` wrote (step_*.qps, in order), each warm-started as it
// supports it, interleaved over rounds in one run.
//
//   compare_daqp --sequence DIR [--rounds R] [--label NAME] [--per-qp]
//
// pathmpc: one ActiveSetSolver, the previous working set and the update mask of what changed
// (as `qp_solve --sequence` does). DAQP: one workspace set up on the first QP; every later QP
// through daqp_update_ldp with the parts that changed (Rinv and M when H or A did, else v and d)
// and DAQP's hot start (the working set it keeps; handed back as the sense when H or A changed).
// Each round runs the whole sequence through both, alternating which goes first; both are timed by
// the same clock around the call. Per QP the median over rounds is taken; "median" is the median of
// those over the QPs after the first (cold) one and "worst" their maximum. The solutions are
// checked against each other (objective and x). Built only when CMake is given a DAQP build
// (PATHMPC_DAQP_DIR); never required.

#include "../qp_sequence.hpp"

#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/qp/qps.hpp>
#include <pathmpc/sim/metrics.hpp>

extern "C" {
#include <api.h>
#include <utils.h>  // daqp_update_ldp
}

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
using pathmpc::Index;
using Qp = pathmpc::QpProblem<double>;

// One QP in DAQP's form: H and A row-major, bounds [lb; lbA] / [ub; ubA], +-inf as +-DAQP_INF.
struct DaqpData {
  std::vector<double> H, f, A, upper, lower;
};

double finite_or(double v) { return std::max(-DAQP_INF, std::min(DAQP_INF, v)); }

DaqpData to_daqp(const Qp& qp) {
  const Index n = qp.num_variables(), m = qp.num_constraints();
  DaqpData d;
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) d.H.push_back(qp.H(i, j));
  d.f.assign(qp.g.data(), qp.g.data() + n);
  for (Index i = 0; i < m; ++i)
    for (Index j = 0; j < n; ++j) d.A.push_back(qp.A(i, j));
  for (Index i = 0; i < n; ++i) {
    d.upper.push_back(finite_or(qp.ub(i)));
    d.lower.push_back(finite_or(qp.lb(i)));
  }
  for (Index i = 0; i < m; ++i) {
    d.upper.push_back(finite_or(qp.ubA(i)));
    d.lower.push_back(finite_or(qp.lbA(i)));
  }
  return d;
}

double objective(const Qp& qp, const double* x) {
  const Eigen::Map<const pathmpc::VectorX<double>> v(x, qp.num_variables());
  return 0.5 * v.dot(qp.H * v) + qp.g.dot(v);
}

struct Times {
  std::vector<std::vector<double>> us;  // [qp][round]
  std::vector<std::vector<double>> x;   // [qp]: the last round's solution
  std::vector<int> iterations;          // [qp]: the last round's iterations
  int not_optimal{0};
};

// The pathmpc side of one round.
void round_pathmpc(const std::vector<pathmpc::QpsData>& qps, pathmpc::ActiveSetSolver<double>& s,
                   Times& t) {
  for (std::size_t k = 0; k < qps.size(); ++k) {
    const Qp& qp = qps[k].problem;
    const std::uint32_t mask =
        pathmpc_bench::qp_sequence_update_mask(k > 0 ? &qps[k - 1].problem : nullptr, qp);
    if (k == 0) s.clear_working_set();
    const auto t0 = Clock::now();
    const pathmpc::QpResult<double>& r = s.solve(qp, mask);
    const auto t1 = Clock::now();
    t.us[k].push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    t.x[k].assign(r.x.data(), r.x.data() + r.x.size());
    t.iterations[k] = r.iterations;
    t.not_optimal += r.status != pathmpc::QpStatus::optimal;
  }
}

// The DAQP side of one round: a fresh workspace for the first (cold) QP, then updates.
void round_daqp(const std::vector<pathmpc::QpsData>& qps, std::vector<DaqpData>& data, Times& t) {
  const Qp& first = qps.front().problem;
  const int n = int(first.num_variables()), m = n + int(first.num_constraints());
  DAQPProblem problem{};
  problem.n = n;
  problem.m = m;
  problem.ms = n;
  DAQPWorkspace work{};
  std::vector<double> x(static_cast<std::size_t>(n)), lam(static_cast<std::size_t>(m));
  std::vector<int> sense(static_cast<std::size_t>(m), 0);
  DAQPResult res{};
  res.x = x.data();
  res.lam = lam.data();
  for (std::size_t k = 0; k < qps.size(); ++k) {
    DaqpData& d = data[k];
    problem.H = d.H.data();
    problem.f = d.f.data();
    problem.A = d.A.data();
    problem.bupper = d.upper.data();
    problem.blower = d.lower.data();
    int mask = DAQP_UPDATE_v | DAQP_UPDATE_d;
    if (k > 0) {
      if (qps[k - 1].problem.H != qps[k].problem.H) mask |= DAQP_UPDATE_Rinv;
      if (qps[k - 1].problem.A != qps[k].problem.A) mask |= DAQP_UPDATE_M;
    }
    const auto t0 = Clock::now();
    if (mask & (DAQP_UPDATE_Rinv | DAQP_UPDATE_M)) {
      // A new H or A invalidates DAQP's factors of the working set: hand its working set back as
      // the problem's sense, so that the update refactors it (DAQP's hot start across a change
      // of M; without it the next solve runs on stale factors).
      std::copy(work.sense, work.sense + m, sense.begin());
      problem.sense = sense.data();
      mask |= DAQP_UPDATE_sense;
    }
    const int flag =
        k == 0 ? setup_daqp(&problem, &work, nullptr) : daqp_update_ldp(mask, &work, &problem);
    if (flag < 0) throw std::runtime_error("DAQP setup/update failed: " + std::to_string(flag));
    daqp_solve(&res, &work);
    const auto t1 = Clock::now();
    t.us[k].push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    t.x[k] = x;
    t.iterations[k] = res.iter;
    t.not_optimal += res.exitflag != DAQP_EXIT_OPTIMAL;
  }
  free_daqp_workspace(&work);
  free_daqp_ldp(&work);
}

struct Summary {
  double median{0}, worst{0};
  int worst_qp{0};
};

Summary summarise(const Times& t) {
  std::vector<double> per_qp;
  Summary s;
  for (std::size_t k = 1; k < t.us.size(); ++k) {
    const double med = pathmpc::sim::percentile(t.us[k], 0.5);
    per_qp.push_back(med);
    if (med > s.worst) {
      s.worst = med;
      s.worst_qp = int(k);
    }
  }
  s.median = pathmpc::sim::percentile(per_qp, 0.5);
  return s;
}

// --per-qp: one line per QP, the medians over rounds and the iterations of both.
void print_per_qp(const Times& mine, const Times& theirs) {
  for (std::size_t k = 0; k < mine.us.size(); ++k) {
    const double a = pathmpc::sim::percentile(mine.us[k], 0.5);
    const double b = pathmpc::sim::percentile(theirs.us[k], 0.5);
    std::printf("QP %4zu  pathmpc %8.2f us %3d it | DAQP %8.2f us %3d it | ratio %.2f\n", k, a,
                mine.iterations[k], b, theirs.iterations[k], a / b);
  }
}

int run(const std::string& dir, int rounds, const std::string& label, bool per_qp) {
  const std::vector<std::string> files = pathmpc_bench::qp_sequence_files(dir);
  if (files.size() < 2) {
    std::fprintf(stderr, "compare_daqp: fewer than two step_*.qps files in '%s'\n", dir.c_str());
    return 2;
  }
  std::vector<pathmpc::QpsData> qps;
  for (const std::string& f : files) qps.push_back(pathmpc::read_qps_file(f));
  std::vector<DaqpData> data;
  for (const auto& q : qps) {
    if (q.problem.num_variables() != qps.front().problem.num_variables() ||
        q.problem.num_constraints() != qps.front().problem.num_constraints()) {
      std::fprintf(stderr, "compare_daqp: the QPs of '%s' differ in size\n", dir.c_str());
      return 2;
    }
    data.push_back(to_daqp(q.problem));
  }
  const std::size_t count = qps.size();
  Times mine, theirs;
  mine.us.resize(count);
  mine.x.resize(count);
  mine.iterations.resize(count);
  theirs.us.resize(count);
  theirs.x.resize(count);
  theirs.iterations.resize(count);
  pathmpc::ActiveSetSolver<double> solver(qps.front().problem.num_variables(),
                                          qps.front().problem.num_constraints());
  for (int r = 0; r < rounds; ++r) {
    if (r % 2 == 0) {
      round_pathmpc(qps, solver, mine);
      round_daqp(qps, data, theirs);
    } else {
      round_daqp(qps, data, theirs);
      round_pathmpc(qps, solver, mine);
    }
  }
  double obj_rel = 0, x_diff = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const double a = objective(qps[k].problem, mine.x[k].data());
    const double b = objective(qps[k].problem, theirs.x[k].data());
    obj_rel = std::max(obj_rel, std::abs(a - b) / std::max(1.0, std::abs(b)));
    for (std::size_t i = 0; i < mine.x[k].size(); ++i)
      x_diff = std::max(x_diff, std::abs(mine.x[k][i] - theirs.x[k][i]));
  }
  if (per_qp) print_per_qp(mine, theirs);
  const Summary p = summarise(mine), d = summarise(theirs);
  std::printf(
      "%-16s %4zu QPs x %2d rounds  pathmpc median %7.2f us worst %8.2f us (QP %d) | DAQP median "
      "%7.2f us worst %8.2f us (QP %d) | ratio median %.2f worst %.2f | objective rel. diff "
      "%.1e, x diff %.1e, not optimal %d / %d\n",
      label.c_str(), count, rounds, p.median, p.worst, p.worst_qp, d.median, d.worst, d.worst_qp,
      p.median / d.median, p.worst / d.worst, obj_rel, x_diff, mine.not_optimal,
      theirs.not_optimal);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir, label;
  int rounds = 15;
  bool per_qp = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--sequence" && i + 1 < argc) {
      dir = argv[++i];
    } else if (a == "--rounds" && i + 1 < argc) {
      rounds = std::atoi(argv[++i]);
    } else if (a == "--label" && i + 1 < argc) {
      label = argv[++i];
    } else if (a == "--per-qp") {
      per_qp = true;
    } else {
      std::fprintf(stderr,
                   "usage: compare_daqp --sequence DIR [--rounds R] [--label NAME] [--per-qp]\n");
      return 2;
    }
  }
  if (dir.empty() || rounds < 1) {
    std::fprintf(stderr,
                 "usage: compare_daqp --sequence DIR [--rounds R] [--label NAME] [--per-qp]\n");
    return 2;
  }
  if (label.empty()) label = std::filesystem::path(dir).filename().string();
  try {
    return run(dir, rounds, label, per_qp);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "compare_daqp: %s\n", e.what());
    return 1;
  }
}
