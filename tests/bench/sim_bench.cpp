// Robot-steps per second of the simulator, sensing and control included.
//   ./build/tests/bench/sim_bench --benchmark_min_time=2
// Each iteration is one whole run (placement, 3600 s or Table 1's duration, trace); the
// counter robot_steps/s and ns_per_robot_step are what results/PERFORMANCE.md reports. The
// Shared64 ones run simulate_shared for 64 leave rules per iteration, as the evaluator does.

#include <benchmark/benchmark.h>

#include <cmath>
#include <span>

#include "sim/world.h"
#include "tests/bench/bench_scenarios.h"

namespace {

using swarmtune::sim::Scenario;
using namespace swarmtune::bench;

// One whole run per iteration; with leave rules, one seed's runs for all of them at once through
// simulate_shared (the evaluator's path for a generation's 64 genotypes). Robot-steps are counted
// for every rule, so ns_per_robot_step is per simulated robot-step either way.
void run(benchmark::State& state, const Scenario& scenario, std::span<const swarmtune::sim::LeaveRule> rules = {}) {
  const double per_run = scenario.robots * std::round(scenario.duration / scenario.control_step);
  std::uint64_t seed = 1;
  double robot_steps = 0.0;
  for (auto _ : state) {
    if (rules.empty()) {
      auto trace = swarmtune::sim::simulate(scenario, seed++);
      benchmark::DoNotOptimize(trace.counts.data());
      robot_steps += per_run;
    } else {
      auto traces = swarmtune::sim::simulate_shared(scenario, seed++, rules);
      benchmark::DoNotOptimize(traces.data());
      robot_steps += static_cast<double>(rules.size()) * per_run;
    }
  }
  state.counters["robot_steps/s"] = benchmark::Counter(robot_steps, benchmark::Counter::kIsRate);
  state.counters["ns_per_robot_step"] =
      benchmark::Counter(robot_steps * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Fig4a_10robots_3600s(benchmark::State& state) { run(state, fig4a()); }
void BM_Fig4a_Shared64_FirstGeneration(benchmark::State& state) { run(state, fig4a(), generation_rules(true)); }
void BM_Fig4a_Shared64_Plateau(benchmark::State& state) { run(state, fig4a(), generation_rules(false)); }
void BM_Table1_100robots_8323s(benchmark::State& state) { run(state, table1_100()); }
void BM_Scaled_1000robots_3600s(benchmark::State& state) { run(state, swarm_1000()); }

}  // namespace

BENCHMARK(BM_Fig4a_10robots_3600s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Fig4a_Shared64_FirstGeneration)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Fig4a_Shared64_Plateau)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Table1_100robots_8323s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Scaled_1000robots_3600s)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_MAIN();
