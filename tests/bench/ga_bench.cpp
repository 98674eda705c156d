// GA bookkeeping against evaluation: what one generation costs apart from its simulations.
//   BM_BreedAndRank         ranking, statistics and breeding of one generation (pure core)
//   BM_RunGeneration        one generation of run_evolution with an instant objective: the core
//                           plus evaluations.jsonl and generations.csv appends and the fsynced
//                           atomic checkpoint — everything but simulating
//   BM_PaperEvaluation      one genotype on the paper's protocol (50 + 50 trials), robot engine,
//                           2 threads; a generation is 64 of these
// results/performance_ga.md compares them.

#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/generational.h"
#include "ga/run.h"
#include "sim/engine.h"
#include "sim/rng.h"

namespace {

using namespace swarmtune;

// Scores without simulating: a smooth function of (θ, ρ), so the GA has something to rank.
ga::Objective instant_objective() {
  return [](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    std::vector<fitness::Evaluation> out(candidates.size());
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const double dg = std::log10(candidates[i].rho) - 2.78;
      sim::Rng rng(sim::derive_seed(round, {i}));
      out[i].candidate = candidates[i];
      out[i].overall.fitness = candidates[i].theta * std::exp(-dg * dg) + 0.05 * rng.uniform();
      out[i].simulations = 100;
    }
    return out;
  };
}

void BM_BreedAndRank(benchmark::State& state) {
  const ga::GaConfig config;
  ga::GaState ga_state = ga::start(config, 1);
  const ga::Objective objective = instant_objective();
  const std::vector<fitness::Evaluation> evaluations = objective(ga::ask(config, ga_state), 0);
  for (auto _ : state) {
    const ga::GenerationStats stats = ga::summarise(ga_state, evaluations);
    ga::tell(config, 1, ga_state, stats);
    benchmark::DoNotOptimize(ga_state.population.data());
  }
}
BENCHMARK(BM_BreedAndRank);

void BM_RunGeneration(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / ("swarmtune_ga_bench_" + std::to_string(::getpid()));
  const int generations = 20;
  for (auto _ : state) {
    state.PauseTiming();
    std::filesystem::remove_all(dir);
    ga::RunSpec spec;
    spec.ga.generations = generations;
    spec.ga.held_out_trials = 1;
    spec.out_dir = dir.string();
    spec.protocol_toml = fitness::protocol_to_toml(fitness::paper_protocol());
    state.ResumeTiming();
    ga::run_evolution(spec, instant_objective(), instant_objective());
  }
  std::filesystem::remove_all(dir);
  state.SetItemsProcessed(state.iterations() * generations);  // items = generations
}
BENCHMARK(BM_RunGeneration)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PaperEvaluation(benchmark::State& state) {
  fitness::Evaluator evaluator(sim::robot_engine(), fitness::paper_protocol(), {1, 2});
  const std::vector<fitness::Candidate> one = {{1.0, 600.0}};
  std::uint64_t round = 0;
  for (auto _ : state) benchmark::DoNotOptimize(evaluator.evaluate(one, round++));
  state.SetItemsProcessed(state.iterations() * 100);  // items = simulations
}
BENCHMARK(BM_PaperEvaluation)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
