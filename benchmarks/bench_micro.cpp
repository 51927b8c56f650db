// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
//
// bench_micro: Google Benchmark micro-benchmarks of the stages of one MPC step, Np in {20, 35,
// 100}:
//   Frenet projection (warm-started), linearisation + discretisation (Euler / exact, fixed /
//   moving point), condensing (full rebuild vs the time-invariant refresh of g and the bounds),
//   QP solve (warm / cold, over the closed loop's QP sequence), and the whole step().
//
// The QPs are those of the thesis's closed loop (see bench_closed_loop.cpp: straight path, three
// obstacles, start at e_y = -0.4 m, 320 steps, fixed linearisation, double), recorded once per Np.
// QP and step benchmarks time each call with std::chrono (manual time), so that copying the next
// QP's vectors and advancing the plant are not counted.
//
//   bench_micro [--benchmark_filter=Qp] [--benchmark_repetitions=5] ...

#include <pathmpc/condense.hpp>
#include <pathmpc/controller.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/sim/plant.hpp>
#include "../tests/controller_fixture.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <vector>

namespace {

using pathmpc::Index;
using pathmpc::Linearisation;
using Clock = std::chrono::steady_clock;

constexpr int kSteps = 320;

// The thesis's path and obstacles: one definition, shared with the controller tests.
using pathmpc_test::thesis_obstacles;
using pathmpc_test::thesis_path;

template <typename S>
pathmpc::ControllerSettings<S> thesis_settings(Index np, Linearisation lin) {
  pathmpc::ControllerSettings<S> s;
  s.horizon = np;
  s.linearisation = lin;
  s.corridor.road_left = S(1);
  s.corridor.road_right = S(1);
  return s;
}

// The thesis closed loop: controller + plant, restarted after kSteps steps.
template <typename S>
struct ClosedLoop {
  pathmpc::ReferencePath<S> path{thesis_path<S>()};
  pathmpc::MpcController<S> controller;
  pathmpc::sim::Plant<S> plant{};
  S speed{S(0.5)};
  int k = 0;

  ClosedLoop(Index np, Linearisation lin)
      : controller(pathmpc::VehicleParameters<S>{}, path, thesis_settings<S>(np, lin)) {
    controller.set_obstacles(thesis_obstacles<S>());
    restart();
  }
  void restart() {
    plant.reset(pathmpc::Pose2<S>{S(0), S(-0.4), S(0)}, S(0));
    controller.reset(S(0));
    k = 0;
  }
  void advance(S steering) {
    plant.step(steering, speed, controller.settings().sample_time);
    if (++k == kSteps) restart();
  }
};

// ---- Frenet projection -------------------------------------------------------------------------

void BM_FrenetProjectWarm(benchmark::State& state) {
  const pathmpc::ReferencePath<double> path = thesis_path<double>();
  pathmpc::FrenetProjector<double> proj(path);
  std::vector<pathmpc::Pose2<double>> poses;
  for (int k = 0; k < kSteps; ++k)
    poses.push_back({0.025 * k, 0.3 * std::cos(0.02 * k), 0.1 * std::sin(0.05 * k)});
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(proj.project(poses[i]));
    i = i + 1 == poses.size() ? 0 : i + 1;
  }
}
BENCHMARK(BM_FrenetProjectWarm);

// ---- linearisation + discretisation ------------------------------------------------------------

template <pathmpc::Discretisation D, Linearisation L>
void BM_Linearise(benchmark::State& state) {
  const Index np = state.range(0);
  const pathmpc::SpatialBicycle<double> model(0.32);
  pathmpc::VectorX<double> kappa = pathmpc::VectorX<double>::Zero(np);
  pathmpc::MatrixX<double> x_bar(2, np), u_bar(1, np);
  for (Index k = 0; k < np; ++k) {
    x_bar.col(k) << 0.2 * std::cos(0.1 * double(k)), 0.05 * std::sin(0.1 * double(k));
    u_bar(0, k) = 0.04 * std::sin(0.07 * double(k));
  }
  pathmpc::LinearModelSequence<double> out(np);
  const double ds = 0.025;
  for (auto _ : state) {
    if (L == Linearisation::fixed)
      pathmpc::linearise_fixed(model, kappa, ds, 0.5, D, out);
    else
      pathmpc::linearise_moving(model, kappa, x_bar, u_bar, ds, 0.5, D, out);
    benchmark::DoNotOptimize(out.A.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK_TEMPLATE(BM_Linearise, pathmpc::Discretisation::euler, Linearisation::fixed)
    ->Name("BM_LineariseEulerFixed")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100);
BENCHMARK_TEMPLATE(BM_Linearise, pathmpc::Discretisation::exact, Linearisation::fixed)
    ->Name("BM_LineariseExactFixed")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100);
BENCHMARK_TEMPLATE(BM_Linearise, pathmpc::Discretisation::euler, Linearisation::moving)
    ->Name("BM_LineariseEulerMoving")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100);
BENCHMARK_TEMPLATE(BM_Linearise, pathmpc::Discretisation::exact, Linearisation::moving)
    ->Name("BM_LineariseExactMoving")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100);

// ---- condensing --------------------------------------------------------------------------------

// rebuild = true: H and A from scratch every call (as with a moving linearisation);
// false: the same stage matrices every call, so only g, the bounds and the constant are refreshed.
template <bool Rebuild>
void BM_Condense(benchmark::State& state) {
  const Index np = state.range(0);
  const pathmpc::SpatialBicycle<double> model(0.32);
  pathmpc::LinearModelSequence<double> seq(np);
  pathmpc::linearise_fixed(model, pathmpc::VectorX<double>::Zero(np).eval(), 0.025, 0.5,
                           pathmpc::Discretisation::euler, seq);
  pathmpc::StageData<double> data(np);
  for (Index k = 0; k < np; ++k) data.set_corridor(k, -0.9, 0.9);
  for (Index k = np / 3; k < np / 3 + 6 && k < np; ++k) data.set_corridor(k, -0.9, -0.19);
  const pathmpc::CostWeights<double> w{};
  const pathmpc::OcpLayout layout(np);
  pathmpc::QpProblem<double> qp(layout.num_variables(), layout.num_constraints());
  pathmpc::Condenser<double> cond(np);
  pathmpc::Condenser<double>::AugmentedVector xa0(3);
  xa0 << -0.3, 0.1, 0.02;
  cond.condense(seq, xa0, data, w, qp);
  for (auto _ : state) {
    if (Rebuild) cond.invalidate();
    xa0(0) = -xa0(0);
    benchmark::DoNotOptimize(cond.condense(seq, xa0, data, w, qp));
    benchmark::ClobberMemory();
  }
}
BENCHMARK_TEMPLATE(BM_Condense, true)->Name("BM_CondenseRebuild")->Arg(20)->Arg(35)->Arg(100);
BENCHMARK_TEMPLATE(BM_Condense, false)->Name("BM_CondenseRefresh")->Arg(20)->Arg(35)->Arg(100);

// ---- QP solve ----------------------------------------------------------------------------------

// The closed loop's QPs at one Np (fixed linearisation, double): H and A are those of the first
// step (constant on the straight path; checked), the vectors are kept per step, together with the
// optimal working set of each step.
struct QpSequence {
  pathmpc::QpProblem<double> qp;
  std::vector<pathmpc::VectorX<double>> g, lbA, ubA, lb, ub;
  std::vector<pathmpc::ActiveSetSolver<double>::WorkingSet> optimal_ws;
  bool constant_structure = true;
  Index np = 0;

  void load(std::size_t k) {
    qp.g = g[k];
    qp.lbA = lbA[k];
    qp.ubA = ubA[k];
    qp.lb = lb[k];
    qp.ub = ub[k];
  }
};

const QpSequence& qp_sequence(Index np) {
  static std::map<Index, std::unique_ptr<QpSequence>> cache;
  std::unique_ptr<QpSequence>& slot = cache[np];
  if (slot) return *slot;
  slot = std::make_unique<QpSequence>();
  QpSequence& s = *slot;
  s.np = np;
  ClosedLoop<double> loop(np, Linearisation::fixed);
  for (int k = 0; k < kSteps; ++k) {
    const pathmpc::StepResult<double>& r =
        loop.controller.step(loop.plant.measured_pose(), loop.speed);
    const pathmpc::QpProblem<double>& q = loop.controller.last_qp();
    if (k == 0) {
      s.qp = q;
    } else if (!(q.H == s.qp.H) || !(q.A == s.qp.A)) {
      s.constant_structure = false;
    }
    s.g.push_back(q.g);
    s.lbA.push_back(q.lbA);
    s.ubA.push_back(q.ubA);
    s.lb.push_back(q.lb);
    s.ub.push_back(q.ub);
    loop.advance(r.steering);
  }
  const pathmpc::OcpLayout layout(np);
  pathmpc::ActiveSetSolver<double> solver(layout.num_variables(), layout.num_constraints(),
                                          thesis_settings<double>(np, {}).qp);
  for (std::size_t k = 0; k < s.g.size(); ++k) {
    s.load(k);
    solver.solve(s.qp, pathmpc::kQpUpdateAll);
    s.optimal_ws.push_back(solver.working_set());
  }
  return s;
}

enum class Start { warm_shifted, warm_optimal, cold, cold_refactor };

// Solves the closed loop's QPs in order, one per benchmark iteration.
//   warm_shifted:  from the previous QP's final working set shifted by one stage (the controller)
//   warm_optimal:  from this QP's own optimal working set (the best a warm start can do)
//   cold:          from an empty working set, Cholesky factor and normals kept
//   cold_refactor: from an empty working set, H factorised and normals recomputed (kQpUpdateAll)
template <Start St>
void BM_QpSolve(benchmark::State& state) {
  const Index np = state.range(0);
  QpSequence& seq = const_cast<QpSequence&>(qp_sequence(np));
  const pathmpc::OcpLayout layout(np);
  pathmpc::ActiveSetSolver<double> solver(layout.num_variables(), layout.num_constraints(),
                                          thesis_settings<double>(np, {}).qp);
  pathmpc::ActiveSetSolver<double>::WorkingSet ws(layout.working_set_size());
  const std::uint32_t keep = seq.constant_structure
                                 ? (pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds)
                                 : pathmpc::kQpUpdateAll;
  const std::uint32_t mask = St == Start::cold_refactor ? pathmpc::kQpUpdateAll : keep;
  seq.load(0);
  solver.solve(seq.qp, pathmpc::kQpUpdateAll);
  std::size_t k = 0;
  double iterations = 0, failures = 0;
  for (auto _ : state) {
    k = k + 1 == seq.g.size() ? 0 : k + 1;
    seq.load(k);
    switch (St) {
      case Start::warm_shifted:
        if (k == 0) {
          solver.clear_working_set();
        } else {
          layout.shift_working_set(solver.working_set(), ws);
          solver.set_working_set(ws);
        }
        break;
      case Start::warm_optimal:
        solver.set_working_set(seq.optimal_ws[k]);
        break;
      case Start::cold:
      case Start::cold_refactor:
        solver.clear_working_set();
        break;
    }
    const auto t0 = Clock::now();
    const pathmpc::QpResult<double>& r = solver.solve(seq.qp, mask);
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(r.x.data());
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    iterations += r.iterations;
    failures += pathmpc::usable(r.status) ? 0 : 1;
  }
  state.counters["qp_iter"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["failed"] = benchmark::Counter(failures);
  state.counters["const_HA"] = seq.constant_structure ? 1 : 0;
}
BENCHMARK_TEMPLATE(BM_QpSolve, Start::warm_shifted)
    ->Name("BM_QpSolveWarmShifted")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();
BENCHMARK_TEMPLATE(BM_QpSolve, Start::warm_optimal)
    ->Name("BM_QpSolveWarmOptimal")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();
BENCHMARK_TEMPLATE(BM_QpSolve, Start::cold)
    ->Name("BM_QpSolveCold")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();
BENCHMARK_TEMPLATE(BM_QpSolve, Start::cold_refactor)
    ->Name("BM_QpSolveColdRefactor")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();

// ---- the whole step ----------------------------------------------------------------------------

template <typename S, Linearisation L>
void BM_Step(benchmark::State& state) {
  const Index np = state.range(0);
  ClosedLoop<S> loop(np, L);
  double failures = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const pathmpc::StepResult<S>& r = loop.controller.step(loop.plant.measured_pose(), loop.speed);
    const auto t1 = Clock::now();
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    failures += pathmpc::usable(r.status) ? 0 : 1;
    loop.advance(r.steering);
  }
  state.counters["failed"] = benchmark::Counter(failures);
}
BENCHMARK_TEMPLATE(BM_Step, double, Linearisation::fixed)
    ->Name("BM_StepFixedDouble")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();
BENCHMARK_TEMPLATE(BM_Step, double, Linearisation::moving)
    ->Name("BM_StepMovingDouble")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();
BENCHMARK_TEMPLATE(BM_Step, float, Linearisation::fixed)
    ->Name("BM_StepFixedFloat")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();
BENCHMARK_TEMPLATE(BM_Step, float, Linearisation::moving)
    ->Name("BM_StepMovingFloat")
    ->Arg(20)
    ->Arg(35)
    ->Arg(100)
    ->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
