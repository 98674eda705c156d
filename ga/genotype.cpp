#include "ga/genotype.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace swarmtune::ga {

std::string_view to_string(RhoEncoding encoding) { return encoding == RhoEncoding::log10 ? "log10" : "linear"; }

RhoEncoding parse_rho_encoding(std::string_view text, std::string_view field) {
  if (text == "log10" || text == "log") return RhoEncoding::log10;
  if (text == "linear") return RhoEncoding::linear;
  throw std::invalid_argument(std::string(field) + " = \"" + std::string(text) +
                              "\" is not an encoding; allowed: \"log10\", \"linear\"");
}

fitness::Candidate decode(const Genotype& genotype, RhoEncoding encoding) {
  const double rho = encoding == RhoEncoding::log10 ? std::pow(10.0, genotype.rho_gene) : genotype.rho_gene;
  return {genotype.theta, rho};
}

Genotype encode(const fitness::Candidate& candidate, RhoEncoding encoding) {
  const double gene = encoding == RhoEncoding::log10 ? std::log10(candidate.rho) : candidate.rho;
  return {candidate.theta, gene};
}

double clip(double value, double lo, double hi) { return std::clamp(value, lo, hi); }

Genotype clip(const Genotype& genotype, const GeneBounds& bounds) {
  return {clip(genotype.theta, bounds.theta_min, bounds.theta_max),
          clip(genotype.rho_gene, bounds.rho_gene_min, bounds.rho_gene_max), genotype.extra};
}

bool within(const Genotype& genotype, const GeneBounds& bounds) {
  return genotype.theta >= bounds.theta_min && genotype.theta <= bounds.theta_max &&
         genotype.rho_gene >= bounds.rho_gene_min && genotype.rho_gene <= bounds.rho_gene_max;
}

}  // namespace swarmtune::ga
