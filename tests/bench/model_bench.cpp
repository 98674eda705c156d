// Benchmarks of the mean-field model: Figure 1's whole sweep (the issue's < 10 s budget) at 1 and
// 2 threads, and its parts: one Gillespie trial, one ODE trace, one fixed-point search.
//   ./build/tests/bench/model_bench --benchmark_min_time=1s

#include <benchmark/benchmark.h>

#include "sim/model/figure1.h"
#include "sim/model/fixed_points.h"
#include "sim/model/model.h"
#include "sim/model/ode.h"
#include "sim/model/ssa.h"
#include "sim/rng.h"

namespace model = swarmtune::sim::model;
namespace sim = swarmtune::sim;

// The whole Figure 1 sweep: 41 radii × 1000 trials, N = 10, T = 10 h (the committed figure).
static void BM_Figure1Sweep(benchmark::State& state) {
  model::Figure1Config c;
  c.threads = static_cast<int>(state.range(0));
  long trials = 0;
  for (auto _ : state) {
    auto points = model::figure1_sweep(c);
    benchmark::DoNotOptimize(points.data());
    trials += static_cast<long>(c.points) * c.trials;
  }
  state.counters["trials/s"] = benchmark::Counter(static_cast<double>(trials), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Figure1Sweep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The bifurcation data behind the figure: 201 ratios, all fixed points with eigenvalues.
static void BM_Figure1Bifurcation(benchmark::State& state) {
  model::Figure1Config c;
  for (auto _ : state) benchmark::DoNotOptimize(model::figure1_bifurcation(c, 201).size());
}
BENCHMARK(BM_Figure1Bifurcation)->Unit(benchmark::kMillisecond);

// One Gillespie trial to 10 h at a given r2/r1 (in percent), counting events.
static void BM_SsaTrial(benchmark::State& state) {
  model::Figure1Config c;
  c.robots = 10;
  const model::Model m = model::figure1_model(c, static_cast<double>(state.range(0)) / 100.0);
  std::uint64_t t = 0;
  long events = 0;
  for (auto _ : state) {
    sim::Rng rng(sim::derive_seed(1, {t++}));
    model::SsaStats stats;
    benchmark::DoNotOptimize(model::simulate_ssa_final(m, c.duration, rng, &stats).data());
    events += stats.events;
  }
  state.counters["events/s"] = benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SsaTrial)->Arg(100)->Arg(1000)->Unit(benchmark::kMicrosecond);

// One expected-count trace, 3600 s sampled every second (what --engine model does per trial).
static void BM_OdeTrace(benchmark::State& state) {
  model::ModelConfig c;
  c.radii = {0.25, 0.45};
  c.theta = 1.0 / 30.0;
  c.rho = 600.0;
  const model::Model m = model::make_model(c);
  for (auto _ : state) benchmark::DoNotOptimize(model::integrate_trace(m, 3600.0, 1.0, 0).counts.data());
}
BENCHMARK(BM_OdeTrace)->Unit(benchmark::kMicrosecond);

static void BM_FixedPoints(benchmark::State& state) {
  model::ModelConfig c;
  c.radii = {0.25, 0.375};
  const model::Model m = model::make_model(c);
  for (auto _ : state) benchmark::DoNotOptimize(model::find_fixed_points(m).size());
}
BENCHMARK(BM_FixedPoints)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
