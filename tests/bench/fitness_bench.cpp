// Evaluator throughput with a stand-in engine that costs a fixed amount of work per simulation
// (about 1 ms), so that what is measured is the evaluator: scheduling on the TBB pool, the trace
// checks, choice detection on a full-length trace, the reduction. Compare
//   BM_EngineAlone/work:1          the same 400 simulations called one after another, no evaluator;
//   BM_Evaluator/threads:1/work:1  the evaluator on one thread: its overhead is the difference;
//   BM_Evaluator/threads:2/work:1  two threads: the speed-up over one.
// work:0 runs the same with no busy work (the engine only builds its trace), so the difference
// between BM_Evaluator/threads:1/work:0 and BM_EngineAlone/work:0 is the evaluator's own cost per
// simulation, free of the noise of timing two long runs. Timings are wall-clock (UseRealTime).
// Figures: results/performance_fitness.md.

#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "sim/rng.h"
#include "tests/support/traces.h"

namespace {

using namespace swarmtune;

constexpr std::uint64_t kWorkSteps = 1'200'000;  // xoshiro steps per simulation: ≈ 1 ms
constexpr int kCandidates = 4;                   // × 100 paper trials = 400 simulations a round

// A full-size trace (every sample of the scenario, as the robot simulator emits): the group
// gathers on a random resource at a random time, so that choice detection does its real work.
sim::OccupancyTrace plausible_trace(const sim::Scenario& s, sim::Rng& rng) {
  sim::OccupancyTrace trace = swarmtune::test::trace_header(s);
  const auto samples = static_cast<std::size_t>(s.duration / s.sample_period);
  trace.times.reserve(samples);
  trace.counts.reserve(samples * trace.columns());
  const int chosen = static_cast<int>(rng.below(s.resources.size()));
  const double gathered_at = rng.uniform(0.0, s.duration);
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * s.sample_period;
    trace.times.push_back(t);
    const double on = t >= gathered_at ? static_cast<double>(s.robots) - 1.0 : 1.0;
    trace.counts.push_back(static_cast<double>(s.robots) - on);
    for (int r = 0; r < trace.resources; ++r) trace.counts.push_back(r == chosen ? on : 0.0);
  }
  return trace;
}

// `steps` of dependent arithmetic standing in for the physics, then the trace. Deterministic in
// (scenario, seed).
sim::OccupancyTrace busy(const sim::Scenario& s, std::uint64_t seed, std::uint64_t steps) {
  sim::Rng rng(seed);
  std::uint64_t acc = 0;
  for (std::uint64_t k = 0; k < steps; ++k) acc ^= rng.next() + (acc << 1);
  benchmark::DoNotOptimize(acc);
  return plausible_trace(s, rng);
}

sim::Engine engine_with(std::uint64_t steps) {
  return [steps](const sim::Scenario& s, std::uint64_t seed) { return busy(s, seed, steps); };
}

std::vector<fitness::Candidate> candidates() {
  std::vector<fitness::Candidate> out;
  for (int c = 0; c < kCandidates; ++c) out.push_back({1.0 - 0.1 * c, 600.0 * (c + 1)});
  return out;
}

void BM_EngineAlone(benchmark::State& state) {
  const std::uint64_t steps = state.range(0) != 0 ? kWorkSteps : 0;
  const fitness::Protocol protocol = fitness::paper_protocol();
  long simulations = 0;
  for (auto _ : state) {
    for (const fitness::Candidate& c : candidates()) {
      for (std::size_t v = 0; v < protocol.variants.size(); ++v) {
        sim::Scenario scenario = protocol.variants[v].scenario;
        scenario.controller.theta = c.theta;
        scenario.controller.rho = c.rho;
        for (int k = 0; k < protocol.variants[v].trials; ++k) {
          const auto trace = busy(scenario, fitness::trial_seed(1, sim::Stream::trial, 0, v, k), steps);
          benchmark::DoNotOptimize(trace.counts.data());
          ++simulations;
        }
      }
    }
  }
  state.SetItemsProcessed(simulations);
  state.counters["us_per_sim"] = benchmark::Counter(static_cast<double>(simulations) * 1e-6,
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_EngineAlone)->ArgName("work")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_Evaluator(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const std::uint64_t steps = state.range(1) != 0 ? kWorkSteps : 0;
  fitness::Evaluator evaluator(engine_with(steps), fitness::paper_protocol(), {.seed = 1, .threads = threads});
  const auto pool = candidates();
  for (auto _ : state) {
    const auto evaluations = evaluator.evaluate(pool, 0);
    benchmark::DoNotOptimize(evaluations.data());
  }
  state.SetItemsProcessed(evaluator.simulations_run());
  state.counters["us_per_sim"] = benchmark::Counter(static_cast<double>(evaluator.simulations_run()) * 1e-6,
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Evaluator)
    ->ArgNames({"threads", "work"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// Parts of the evaluator's own work per simulation, on one full paper-length trace.
void BM_DetectChoice(benchmark::State& state) {
  const fitness::Protocol protocol = fitness::paper_protocol();
  const auto trace = busy(protocol.variants[0].scenario, 3, 0);
  for (auto _ : state) benchmark::DoNotOptimize(fitness::detect_choice(trace, protocol.choice));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DetectChoice)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
