// Google Benchmark of ActiveSetSolver<double> on MPC-like condensed QPs (n = Np + 2, m = 4 Np):
// a closed-loop sequence (initial lateral offset, two obstacles narrowing the corridor), solved
// in order warm (working set shifted one stage, H and A kept) or cold (empty working set, H and A
// kept). Counters: median / p90 of the solver's own solve_time_us, mean iterations, mean active.
#include "../tests/test_qp_mpc_like.hpp"

#include <pathmpc/qp.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <vector>

namespace {

using pathmpc::ActiveSetSolver;
using pathmpc_test::MpcLikeQp;

/// The QPs of one closed loop (solved warm while it is generated).
struct Sequence {
  MpcLikeQp mpc;
  std::vector<pathmpc::QpProblem<double>> qps;
  explicit Sequence(int np, int steps = 300) : mpc(np) {
    ActiveSetSolver<double> solver(np + 2, 4 * np);
    Eigen::Vector3d x0(0.4, 0.0, 0.0);
    const double ds = 0.025;  // v T [m]
    for (int step = 0; step < steps; ++step) {
      Eigen::VectorXd lo = Eigen::VectorXd::Constant(np, -0.3);
      Eigen::VectorXd hi = Eigen::VectorXd::Constant(np, 0.3);
      for (int k = 0; k < np; ++k) {
        const double s = ds * (step + k + 1);
        if (s > 2.0 && s < 2.3) hi(k) = -0.08;  // obstacle on the left: pass right
        if (s > 4.0 && s < 4.3) lo(k) = 0.08;   // on the right: pass left
      }
      mpc.update(x0, lo, hi);
      qps.push_back(mpc.qp);
      if (step > 0) solver.set_working_set(mpc.shifted(solver.working_set()));
      const auto& r = solver.solve(mpc.qp);
      x0 = MpcLikeQp::step(x0, r.x(0));
    }
  }
};

const Sequence& sequence(int np) {
  static std::map<int, Sequence> cache;
  auto it = cache.find(np);
  if (it == cache.end()) it = cache.emplace(np, Sequence(np)).first;
  return it->second;
}

void run(benchmark::State& state, bool warm) {
  const int np = static_cast<int>(state.range(0));
  const Sequence& seq = sequence(np);
  const int n = np + 2, m = 4 * np;
  ActiveSetSolver<double> solver(n, m);
  ActiveSetSolver<double>::WorkingSet shifted(n + m);
  // One QP object updated in place, as the controller does (its data is in cache, A and H stay).
  pathmpc::QpProblem<double> qp = seq.qps[0];
  solver.solve(qp);  // factorise H, transform A once
  std::vector<double> times;
  times.reserve(1 << 20);
  double iterations = 0.0, active = 0.0;
  std::size_t k = 0, solves = 0;
  const std::uint32_t mask = pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds;
  for (auto _ : state) {
    if (k == 0 || !warm) {
      solver.clear_working_set();
    } else {
      seq.mpc.shift_into(solver.working_set(), shifted);
      solver.set_working_set(shifted);
    }
    const auto& next = seq.qps[k];
    qp.g = next.g;
    qp.lb = next.lb;
    qp.ub = next.ub;
    qp.lbA = next.lbA;
    qp.ubA = next.ubA;
    const auto& r = solver.solve(qp, mask);
    benchmark::DoNotOptimize(r.x.data());
    if (times.size() < times.capacity()) times.push_back(r.solve_time_us);
    iterations += r.iterations;
    active += static_cast<double>(solver.num_active());
    ++solves;
    k = (k + 1) % seq.qps.size();
  }
  std::sort(times.begin(), times.end());
  if (!times.empty()) {
    state.counters["median_us"] = times[times.size() / 2];
    state.counters["p90_us"] = times[std::min(times.size() - 1, times.size() * 9 / 10)];
    state.counters["max_us"] = times.back();
  }
  state.counters["iterations"] = iterations / static_cast<double>(std::max<std::size_t>(solves, 1));
  state.counters["active"] = active / static_cast<double>(std::max<std::size_t>(solves, 1));
  state.counters["n"] = n;
  state.counters["m"] = m;
}

void BM_MpcLikeWarm(benchmark::State& state) { run(state, true); }
void BM_MpcLikeCold(benchmark::State& state) { run(state, false); }

/// Cost of a full update (H and A changed): Cholesky, transformed normals, cold solve.
void BM_MpcLikeFactorise(benchmark::State& state) {
  const int np = static_cast<int>(state.range(0));
  const Sequence& seq = sequence(np);
  ActiveSetSolver<double> solver(np + 2, 4 * np);
  std::size_t k = 0;
  for (auto _ : state) {
    solver.clear_working_set();
    benchmark::DoNotOptimize(solver.solve(seq.qps[k], pathmpc::kQpUpdateAll).x.data());
    k = (k + 1) % seq.qps.size();
  }
}

}  // namespace

BENCHMARK(BM_MpcLikeWarm)->Arg(20)->Arg(50)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcLikeCold)->Arg(20)->Arg(50)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcLikeFactorise)->Arg(20)->Arg(50)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
