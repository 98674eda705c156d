// Robot-steps per second of the simulator, sensing and control included.
//   ./build/tests/bench/sim_bench --benchmark_min_time=2
// Each iteration is one whole run (placement, 3600 s or Table 1's duration, trace); the
// counter robot_steps/s and ns_per_robot_step are what results/PERFORMANCE.md reports.

#include <benchmark/benchmark.h>

#include <cmath>

#include "sim/scenario.h"
#include "sim/world.h"

namespace {

using swarmtune::sim::Scenario;

Scenario fig4a() { return swarmtune::sim::figure4a_scenario(); }

// Table 1, 100 robots: target 0.578 m, arena 2.312 m, 8323.1 s; second resource 1.8× the target.
Scenario table1_100() {
  Scenario s = fig4a();
  s.robots = 100;
  s.arena_radius = 2.312;
  s.duration = 8323.1;
  s.resources[0].radius = 0.578;
  s.resources[1].radius = 1.8 * 0.578;
  return s;
}

// 1000 robots: Table 1's 100-robot set-up with every length scaled by √10 (same density), 1 h.
Scenario swarm_1000() {
  Scenario s = table1_100();
  const double k = std::sqrt(10.0);
  s.robots = 1000;
  s.arena_radius *= k;
  s.resources[0].radius *= k;
  s.resources[1].radius *= k;
  s.duration = 3600.0;
  return s;
}

void run(benchmark::State& state, const Scenario& scenario) {
  std::uint64_t seed = 1;
  double robot_steps = 0.0;
  for (auto _ : state) {
    auto trace = swarmtune::sim::simulate(scenario, seed++);
    benchmark::DoNotOptimize(trace.counts.data());
    robot_steps += scenario.robots * std::round(scenario.duration / scenario.control_step);
  }
  state.counters["robot_steps/s"] = benchmark::Counter(robot_steps, benchmark::Counter::kIsRate);
  state.counters["ns_per_robot_step"] =
      benchmark::Counter(robot_steps * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Fig4a_10robots_3600s(benchmark::State& state) { run(state, fig4a()); }
void BM_Table1_100robots_8323s(benchmark::State& state) { run(state, table1_100()); }
void BM_Scaled_1000robots_3600s(benchmark::State& state) { run(state, swarm_1000()); }

}  // namespace

BENCHMARK(BM_Fig4a_10robots_3600s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Table1_100robots_8323s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scaled_1000robots_3600s)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_MAIN();
