// Evaluator throughput with a stand-in engine that costs a fixed amount of work per simulation
// (about 1 ms), so that what is measured is the evaluator: scheduling on the TBB pool, choice
// detection on a full-length trace, the reduction. Compare
//   BM_EngineAlone            the same simulations called one after another, no evaluator;
//   BM_Evaluator/threads:1    the evaluator on one thread: its overhead is the difference;
//   BM_Evaluator/threads:2    two threads: the speed-up over one.
// All timings are wall-clock (UseRealTime). Figures: results/performance_fitness.md.

#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "sim/rng.h"

namespace {

using namespace swarmtune;

constexpr std::uint64_t kWorkSteps = 1'200'000;  // xoshiro steps per simulation: ≈ 1 ms
constexpr int kCandidates = 4;                 // × 100 paper trials = 400 simulations per round

// A full-size trace (every sample of the scenario, as the robot simulator emits) after
// kWorkSteps of dependent arithmetic standing in for the physics. Deterministic in (scenario,
// seed); the trace is a plausible gathering so that choice detection does its real work.
sim::OccupancyTrace busy_engine(const sim::Scenario& s, std::uint64_t seed) {
  sim::Rng rng(seed);
  std::uint64_t acc = 0;
  for (std::uint64_t k = 0; k < kWorkSteps; ++k) acc ^= rng.next() + (acc << 1);
  benchmark::DoNotOptimize(acc);

  sim::OccupancyTrace trace;
  trace.robots = s.robots;
  trace.resources = static_cast<int>(s.resources.size());
  trace.target = s.target_index();
  trace.duration = s.duration;
  for (const sim::Resource& r : s.resources) trace.appears_at.push_back(r.appears_at);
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

std::vector<fitness::Candidate> candidates() {
  std::vector<fitness::Candidate> out;
  for (int c = 0; c < kCandidates; ++c) out.push_back({1.0 - 0.1 * c, 600.0 * (c + 1)});
  return out;
}

void BM_EngineAlone(benchmark::State& state) {
  const fitness::Protocol protocol = fitness::paper_protocol();
  const int trials = fitness::total_trials(protocol);
  long simulations = 0;
  for (auto _ : state) {
    for (const fitness::Candidate& c : candidates()) {
      for (std::size_t v = 0; v < protocol.variants.size(); ++v) {
        sim::Scenario scenario = protocol.variants[v].scenario;
        scenario.controller.theta = c.theta;
        scenario.controller.rho = c.rho;
        for (int k = 0; k < protocol.variants[v].trials; ++k) {
          const auto trace = busy_engine(scenario, fitness::trial_seed(1, sim::Stream::trial, 0, v, k));
          benchmark::DoNotOptimize(trace.counts.data());
          ++simulations;
        }
      }
    }
  }
  state.SetItemsProcessed(simulations);
  state.counters["sims_per_round"] = static_cast<double>(kCandidates * trials);
}
BENCHMARK(BM_EngineAlone)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_Evaluator(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  fitness::Evaluator evaluator(busy_engine, fitness::paper_protocol(), {.seed = 1, .threads = threads});
  const auto pool = candidates();
  for (auto _ : state) {
    const auto evaluations = evaluator.evaluate(pool, 0);
    benchmark::DoNotOptimize(evaluations.data());
  }
  state.SetItemsProcessed(evaluator.simulations_run());
  state.counters["threads"] = threads;
}
BENCHMARK(BM_Evaluator)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)
    ->UseRealTime()->MinTime(2.0);

// The evaluator's own work per simulation: choice detection on one full paper-length trace.
void BM_DetectChoice(benchmark::State& state) {
  const fitness::Protocol protocol = fitness::paper_protocol();
  const auto trace = busy_engine(protocol.variants[0].scenario, 3);
  for (auto _ : state) benchmark::DoNotOptimize(fitness::detect_choice(trace, protocol.choice));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DetectChoice)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
