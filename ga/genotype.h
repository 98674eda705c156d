#pragma once
// The genotype: two real genes, θ and a gene for ρ. Under the default log encoding the second
// gene is g = log10 ρ, so one mutation σ (1.1) moves ρ by the same fraction of its range wherever
// it sits — the reading under which the paper's σ = 1.1 on ρ ∈ [0, 1e9] makes sense
// (docs/simulator.md, "The GA's encoding"). The linear encoding keeps ρ itself as the gene, as the paper's text
// literally says; its bounds and σ are then in units of ρ.

#include <string>
#include <string_view>
#include <vector>

#include "fitness/evaluator.h"

namespace swarmtune::ga {

enum class RhoEncoding { log10, linear };

std::string_view to_string(RhoEncoding encoding);
// "log10" or "linear"; throws std::invalid_argument naming `field` and the allowed values.
RhoEncoding parse_rho_encoding(std::string_view text, std::string_view field);

struct Genotype {
  double theta = 1.0;     // Q's maximum, a per-decision probability
  double rho_gene = 0.0;  // log10 ρ (log encoding) or ρ (linear)
  // The genes of an N-dimensional space's further parameters (ga/space.h), in its order; empty
  // for the paper's (θ, ρ).
  std::vector<double> extra{};

  friend bool operator==(const Genotype&, const Genotype&) = default;
};

// Inclusive box in gene space.
struct GeneBounds {
  double theta_min = 0.0;
  double theta_max = 1.0;
  double rho_gene_min = 0.0;  // gene units: decades under log10, ρ under linear
  double rho_gene_max = 9.0;
};

// θ and ρ only (extra genes are ignored: ga/space.h's decode(genotype, config) handles them).
fitness::Candidate decode(const Genotype& genotype, RhoEncoding encoding);
// Inverse of decode; ρ must be > 0 under log encoding.
Genotype encode(const fitness::Candidate& candidate, RhoEncoding encoding);

double clip(double value, double lo, double hi);
// θ and the ρ gene; extra genes are passed through (clip) or not looked at (within).
Genotype clip(const Genotype& genotype, const GeneBounds& bounds);
bool within(const Genotype& genotype, const GeneBounds& bounds);

}  // namespace swarmtune::ga
