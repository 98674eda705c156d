#include "ga/breed.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>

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
  const GeneBounds& b = config.bounds;
  const GeneOp op_theta = vary_gene(genotype.theta, b.theta_min, b.theta_max, config.sigma_theta,
                                    config.mutation_probability, config.reinit_probability, rng);
  const GeneOp op_rho = vary_gene(genotype.rho_gene, b.rho_gene_min, b.rho_gene_max, config.sigma_rho_gene,
                                  config.mutation_probability, config.reinit_probability, rng);
  if (ops) {
    ops[0] = op_theta;
    ops[1] = op_rho;
  }
  // Then every further gene with its own parameter's bounds and σ (after θ and ρ, so the paper's
  // two genes draw exactly what they drew before).
  for (std::size_t i = 0; i < genotype.extra.size(); ++i) {
    const Parameter& p = config.extra_parameters[i];
    const GeneOp op = vary_gene(genotype.extra[i], p.gene_lo(), p.gene_hi(), p.sigma, config.mutation_probability,
                                config.reinit_probability, rng);
    if (ops) ops[2 + i] = op;
  }
  return genotype;
}

std::vector<Genotype> initial_population(const GaConfig& config, sim::Rng& rng) {
  const GeneBounds& b = config.bounds;
  std::vector<Genotype> population(static_cast<std::size_t>(config.population));
  for (Genotype& g : population) {
    g.theta = b.theta_min + (b.theta_max - b.theta_min) * rng.uniform();
    g.rho_gene = b.rho_gene_min + (b.rho_gene_max - b.rho_gene_min) * rng.uniform();
    for (const Parameter& p : config.extra_parameters)
      g.extra.push_back(p.gene_lo() + (p.gene_hi() - p.gene_lo()) * rng.uniform());
  }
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
