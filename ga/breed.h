#pragma once
// Selection and reproduction of the paper's generational GA: rank, clone the elite, breed the
// rest from parents drawn uniformly among the best, vary each gene. No crossover (the paper has
// none). Every draw comes from the Rng passed in.

#include <cstddef>
#include <span>
#include <vector>

#include "ga/config.h"
#include "ga/genotype.h"
#include "sim/rng.h"

namespace swarmtune::ga {

// Indices of `fitness` from best to worst. Non-finite values (invalid evaluations) rank last;
// ties keep index order, so ranking is deterministic.
std::vector<std::size_t> rank_by_fitness(std::span<const double> fitness);

enum class GeneOp { kept, mutated, reinitialised };

// One gene of one child: re-drawn uniformly in [lo, hi] with probability p_reinit, otherwise
// moved by N(0, σ) and clipped with probability p_mutate, otherwise kept. One uniform draw
// decides, so the two events are exclusive and their rates are exactly the configured ones.
GeneOp vary_gene(double& gene, double lo, double hi, double sigma, double p_mutate, double p_reinit, sim::Rng& rng);

// Every gene varied in the space's order (the paper's: θ, the ρ gene, then the declared settings),
// each with its parameter's bounds and σ; `ops`, if given, receives dimension(config) outcomes in
// that order.
Genotype vary(const GaConfig& config, Genotype genotype, sim::Rng& rng, GeneOp* ops = nullptr);

// Generation 0: every gene uniform within its bounds, in the space's order, genotype by genotype.
std::vector<Genotype> initial_population(const GaConfig& config, sim::Rng& rng);

// The next generation from the current one and its ranking (rank_by_fitness order).
// Positions [0, elite_count) are the best genotypes unchanged, in rank order; each other
// position is a child of ranked[rng.below(parent_count)], varied gene by gene.
// `parents`, if given, receives each position's parent index into `current`.
std::vector<Genotype> breed(const GaConfig& config, std::span<const Genotype> current,
                            std::span<const std::size_t> ranked, sim::Rng& rng,
                            std::vector<std::size_t>* parents = nullptr);

}  // namespace swarmtune::ga
