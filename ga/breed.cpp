#include "ga/breed.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>

#include "ga/space.h"

namespace swarmtune::ga {

std::vector<std::size_t> rank_by_fitness(std::span<const double> fitness) {
  std::vector<std::size_t> order(fitness.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const bool fa = std::isfinite(fitness[a]), fb = std::isfinite(fitness[b]);
    if (fa != fb) return fa;
    return fa && fitness[a] > fitness[b];
  });
  return order;
}

GeneOp vary_gene(double& gene, double lo, double hi, double sigma, double p_mutate, double p_reinit, sim::Rng& rng) {
  const double u = rng.uniform();
  if (u < p_reinit) {
    gene = lo + (hi - lo) * rng.uniform();
    return GeneOp::reinitialised;
  }
  if (u < p_reinit + p_mutate) {
    gene = clip(gene + sigma * rng.normal(), lo, hi);
    return GeneOp::mutated;
  }
  return GeneOp::kept;
}

Genotype vary(const GaConfig& config, Genotype genotype, sim::Rng& rng, GeneOp* ops) {
  // Every gene in the space's order with its own parameter's bounds and σ: for the paper problem
  // θ, then the ρ gene, then the declared settings, so the paper's two genes draw exactly what
  // they always drew. A categorical gene that mutates is re-drawn uniformly (an index has no
  // neighbours), with the same single draw deciding which event happens.
  const std::vector<Parameter> space = parameters(config);
  assert(genotype.genes.size() == space.size());
  for (std::size_t i = 0; i < space.size(); ++i) {
    const Parameter& p = space[i];
    const bool categorical = p.type == ParameterType::categorical;
    const GeneOp op = vary_gene(
        genotype.genes[i], p.gene_lo(), p.gene_hi(), p.sigma, categorical ? 0.0 : config.mutation_probability,
        categorical ? config.reinit_probability + config.mutation_probability : config.reinit_probability, rng);
    if (ops) ops[i] = op;
  }
  return genotype;
}

std::vector<Genotype> initial_population(const GaConfig& config, sim::Rng& rng) {
  const std::vector<Parameter> space = parameters(config);
  std::vector<Genotype> population(static_cast<std::size_t>(config.population));
  for (Genotype& g : population)
    for (const Parameter& p : space) g.genes.push_back(p.gene_lo() + (p.gene_hi() - p.gene_lo()) * rng.uniform());
  return population;
}

std::vector<Genotype> breed(const GaConfig& config, std::span<const Genotype> current,
                            std::span<const std::size_t> ranked, sim::Rng& rng, std::vector<std::size_t>* parents) {
  assert(current.size() == ranked.size());
  const auto size = static_cast<std::size_t>(config.population);
  const auto elite = static_cast<std::size_t>(elite_count(config));
  const auto pool =
      std::min(static_cast<std::uint64_t>(parent_count(config)), static_cast<std::uint64_t>(ranked.size()));
  std::vector<Genotype> next;
  next.reserve(size);
  if (parents) parents->clear();
  for (std::size_t i = 0; i < elite && i < ranked.size(); ++i) {
    next.push_back(current[ranked[i]]);
    if (parents) parents->push_back(ranked[i]);
  }
  while (next.size() < size) {
    const std::size_t parent = ranked[rng.below(pool)];
    next.push_back(vary(config, current[parent], rng));
    if (parents) parents->push_back(parent);
  }
  return next;
}

}  // namespace swarmtune::ga
