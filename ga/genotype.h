#pragma once
// The genotype: one real gene per parameter of the problem's space (ga/space.h), in the space's
// order. A gene is in the parameter's gene units: the value itself under a linear scale, log10 of
// it under a log scale, the index of a choice (in [0, choices)) for a categorical parameter. The
// paper's space is θ then a gene for ρ: under the default log encoding g = log10 ρ, so one mutation
// σ (1.1) moves ρ by the same fraction of its range wherever it sits — the reading under which the
// paper's σ = 1.1 on ρ ∈ [0, 1e9] makes sense (docs/simulator.md, "The GA's encoding"). The linear
// encoding keeps ρ itself as the gene, as the paper's text literally says; its bounds and σ are
// then in units of ρ.

#include <string>
#include <string_view>
#include <vector>

namespace swarmtune::ga {

enum class RhoEncoding { log10, linear };

std::string_view to_string(RhoEncoding encoding);
// "log10" or "linear"; throws std::invalid_argument naming `field` and the allowed values.
RhoEncoding parse_rho_encoding(std::string_view text, std::string_view field);

struct Genotype {
  std::vector<double> genes{};  // gene units, the space's order

  friend bool operator==(const Genotype&, const Genotype&) = default;
};

// The paper problem's box in gene space for θ and the ρ gene (GaConfig::bounds): inclusive.
struct GeneBounds {
  double theta_min = 0.0;
  double theta_max = 1.0;
  double rho_gene_min = 0.0;  // gene units: decades under log10, ρ under linear
  double rho_gene_max = 9.0;
};

double clip(double value, double lo, double hi);

}  // namespace swarmtune::ga
