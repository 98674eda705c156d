#include "ga/generational.h"

#include <bit>
#include <cassert>
#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "ga/breed.h"
#include "ga/space.h"
#include "sim/rng.h"

namespace swarmtune::ga {
namespace {

sim::Rng generation_rng(std::uint64_t seed, std::uint64_t generation) {
  return sim::Rng(sim::derive_seed(seed, {sim::stream_id(sim::Stream::ga), generation}));
}

// Bit patterns, so that equality is exact and -0.0 / 0.0 never matter for a map key.
using Key = std::vector<std::uint64_t>;
Key key(const fitness::Candidate& c) {
  Key k = {std::bit_cast<std::uint64_t>(c.theta), std::bit_cast<std::uint64_t>(c.rho)};
  for (const fitness::Setting& s : c.extra) k.push_back(std::bit_cast<std::uint64_t>(s.value));
  return k;
}
Key key(const Genotype& g) {
  Key k;
  for (double gene : g.genes) k.push_back(std::bit_cast<std::uint64_t>(gene));
  return k;
}

}  // namespace

double score(const fitness::Evaluation& evaluation) {
  if (!evaluation.valid || !std::isfinite(evaluation.overall.fitness)) return std::numeric_limits<double>::quiet_NaN();
  return evaluation.overall.fitness;
}

GaState start(const GaConfig& config, std::uint64_t seed) {
  sim::Rng rng = generation_rng(seed, 0);
  GaState state{0, initial_population(config, rng)};
  // Warm start (evolve --from): the given points take the first places. The whole population is
  // drawn first, so the places after them hold what they would hold without them.
  const std::vector<Parameter> space = parameters(config);
  for (std::size_t i = 0; i < config.initial.size() && i < state.population.size(); ++i) {
    Genotype g;
    for (std::size_t k = 0; k < space.size(); ++k) g.genes.push_back(space[k].gene(config.initial[i][k]));
    state.population[i] = clip(g, config);
  }
  return state;
}

std::vector<fitness::Candidate> ask(const GaConfig& config, const GaState& state) {
  std::vector<fitness::Candidate> candidates;
  candidates.reserve(state.population.size());
  for (const Genotype& g : state.population) candidates.push_back(decode(g, config));
  return candidates;
}

std::vector<fitness::Evaluation> evaluate_population(const Objective& objective,
                                                     std::span<const fitness::Candidate> candidates,
                                                     std::uint64_t round, bool deduplicate) {
  if (!deduplicate) return objective(candidates, round);
  std::map<Key, std::size_t> first;  // key → unique index
  std::vector<std::size_t> source(candidates.size());
  std::vector<fitness::Candidate> unique;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const auto [it, inserted] = first.emplace(key(candidates[i]), unique.size());
    if (inserted) unique.push_back(candidates[i]);
    source[i] = it->second;
  }
  std::vector<fitness::Evaluation> unique_results = objective(unique, round);
  assert(unique_results.size() == unique.size());
  std::vector<fitness::Evaluation> results(candidates.size());
  std::vector<bool> used(unique.size(), false);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const std::size_t u = source[i];
    results[i] = unique_results[u];
    if (used[u]) results[i].simulations = 0;  // a copy: nothing was simulated for it
    used[u] = true;
  }
  return results;
}

GenerationStats summarise(const GaState& state, std::span<const fitness::Evaluation> evaluations) {
  assert(evaluations.size() == state.population.size());
  GenerationStats stats;
  stats.generation = state.generation;
  std::vector<double> scores(evaluations.size());
  double sum = 0.0;
  int valid = 0;
  for (std::size_t i = 0; i < evaluations.size(); ++i) {
    scores[i] = score(evaluations[i]);
    stats.simulations += evaluations[i].simulations;
    if (std::isfinite(scores[i])) {
      sum += scores[i];
      ++valid;
    } else {
      ++stats.invalid;
    }
  }
  stats.ranked = rank_by_fitness(scores);
  stats.best = stats.ranked.front();
  stats.best_fitness = scores[stats.best];
  stats.mean_fitness = valid > 0 ? sum / valid : std::numeric_limits<double>::quiet_NaN();
  if (valid > 1) {
    double squares = 0.0;
    for (double s : scores)
      if (std::isfinite(s)) squares += (s - stats.mean_fitness) * (s - stats.mean_fitness);
    stats.std_fitness = std::sqrt(squares / (valid - 1));
  }
  std::map<Key, int> seen;
  for (const Genotype& g : state.population) seen.emplace(key(g), 0);
  stats.distinct = static_cast<int>(seen.size());
  return stats;
}

void tell(const GaConfig& config, std::uint64_t seed, GaState& state, const GenerationStats& stats) {
  sim::Rng rng = generation_rng(seed, state.generation + 1);
  state.population = breed(config, state.population, stats.ranked, rng);
  state.generation += 1;
}

std::vector<Ranked> top_distinct(const GaState& state, const GenerationStats& stats,
                                 std::span<const fitness::Evaluation> evaluations, int count) {
  std::vector<Ranked> top;
  for (std::size_t position : stats.ranked) {
    if (static_cast<int>(top.size()) >= count) break;
    const Genotype& g = state.population[position];
    bool duplicate = false;
    for (const Ranked& r : top) duplicate = duplicate || r.genotype == g;
    if (!duplicate) top.push_back({g, score(evaluations[position])});
  }
  return top;
}

}  // namespace swarmtune::ga
