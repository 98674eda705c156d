#pragma once
// The paper's generational GA as ask/tell steps over a plain state, so the run loop (ga/run.h),
// an optimiser comparison or a test can drive it. All randomness of generation g comes from
// Rng(derive_seed(seed, {Stream::ga, g})): the state is only (generation, population), which is
// what makes a checkpoint restore the run exactly with no RNG state saved.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "fitness/evaluator.h"
#include "ga/config.h"
#include "ga/genotype.h"
#include "ga/objective.h"

namespace swarmtune::ga {

struct GaState {
  std::uint64_t generation = 0;      // the generation `population` is, i.e. the next evaluated
  std::vector<Genotype> population;  // config.population genotypes
};

// Generation 0: uniform within bounds, its first places config.initial's points (evolve --from).
GaState start(const GaConfig& config, std::uint64_t seed);

// The candidates (θ, ρ) of the current generation, population order.
std::vector<fitness::Candidate> ask(const GaConfig& config, const GaState& state);

// Evaluates every genotype on round `round`. With `deduplicate`, genotypes equal to an earlier
// one in the batch are not simulated again but get a copy of its evaluation with simulations = 0:
// under common random numbers equal genotypes see equal trial seeds, so the copy is exactly what
// simulating would give. Without common random numbers pass false.
std::vector<fitness::Evaluation> evaluate_population(const Objective& objective,
                                                     std::span<const fitness::Candidate> candidates,
                                                     std::uint64_t round, bool deduplicate);

struct GenerationStats {
  std::uint64_t generation = 0;
  std::vector<std::size_t> ranked;  // positions, best first
  std::size_t best = 0;             // = ranked[0]
  double best_fitness = 0.0;
  double mean_fitness = 0.0;  // over valid evaluations
  double std_fitness = 0.0;   // sample standard deviation, 0 with fewer than two
  int invalid = 0;
  int distinct = 0;      // distinct genotypes
  long simulations = 0;  // run by this generation
};

GenerationStats summarise(const GaState& state, std::span<const fitness::Evaluation> evaluations);

// Breeds generation + 1 from the evaluated current one (stats.ranked) and steps the state.
void tell(const GaConfig& config, std::uint64_t seed, GaState& state, const GenerationStats& stats);

// The first `count` distinct genotypes in rank order, with their training fitness.
struct Ranked {
  Genotype genotype;
  double fitness = 0.0;
};
std::vector<Ranked> top_distinct(const GaState& state, const GenerationStats& stats,
                                 std::span<const fitness::Evaluation> evaluations, int count);

}  // namespace swarmtune::ga
