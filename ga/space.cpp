#include "ga/space.h"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "ga/config.h"
#include "sim/scenario.h"

namespace swarmtune::ga {

std::string_view to_string(Scale scale) { return scale == Scale::log10 ? "log" : "linear"; }
std::string_view to_string(ParameterType type) { return type == ParameterType::integer ? "integer" : "real"; }

double Parameter::gene_lo() const {
  if (gene_min) return *gene_min;
  return scale == Scale::log10 ? std::log10(lo) : lo;
}
double Parameter::gene_hi() const {
  if (gene_max) return *gene_max;
  return scale == Scale::log10 ? std::log10(hi) : hi;
}

double Parameter::value(double g) const {
  double v = scale == Scale::log10 ? std::pow(10.0, g) : g;
  if (type == ParameterType::integer) v = std::round(v);
  return v;
}

double Parameter::gene(double v) const { return scale == Scale::log10 ? std::log10(v) : v; }

std::string extra_setting_keys() {
  std::string all;
  for (std::string_view key : sim::setting_keys())
    if (key != "theta" && key != "rho") all += (all.empty() ? "" : ", ") + std::string(key);
  return all;
}

std::string real_step_time_refusal(const std::string& name) {
  if (sim::is_switch_key(name))
    return fmt::format(
        "{} is a switch (0 or 1), which no other value of a real range is; declare type = "
        "\"integer\" with range = [0, 1]",
        name);
  return fmt::format(
      "{} must be a whole number of control steps (0.1 s by default), which almost no value "
      "of a real range is; declare type = \"integer\" (whole seconds)",
      name);
}

bool is_program_name(std::string_view name) {
  if (name.empty() || name.size() > 64 || !std::isalpha(static_cast<unsigned char>(name[0]))) return false;
  for (char ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') return false;
  return name != "theta" && name != "rho" && name != "seed";
}

void validate(const Parameter& p, const std::string& field, bool program_names) {
  const auto fail = [&](std::string_view key, const std::string& value, const std::string& allowed) {
    throw std::invalid_argument(fmt::format("{}.{} = {}: {}", field, key, value, allowed));
  };
  if (program_names) {
    if (!is_program_name(p.name)) fail("name", fmt::format("\"{}\"", p.name), kProgramNameRule);
  } else if (!sim::is_setting_key(p.name) || p.name == "theta" || p.name == "rho") {
    fail("name", fmt::format("\"{}\"", p.name),
         fmt::format("not a scenario setting the space can search (allowed: theta, rho, {})", extra_setting_keys()));
  }
  // A real range of a time the controller counts in control steps would make almost every
  // value an invalid scenario (every evaluation invalid, the search blind); whole seconds are
  // whole numbers of steps at the default 0.1 s step.
  if (!program_names && (sim::is_step_time_key(p.name) || sim::is_switch_key(p.name)) && p.type == ParameterType::real)
    fail("type", "\"real\"", real_step_time_refusal(p.name));
  const std::string range = fmt::format("[{}, {}]", p.lo, p.hi);
  if (!program_names && sim::is_switch_key(p.name) && (p.lo < 0.0 || p.hi > 1.0 || p.scale != Scale::linear))
    fail("range", range, fmt::format("{} is a switch: a linear range within [0, 1]", p.name));
  if (!std::isfinite(p.lo) || !std::isfinite(p.hi)) fail("range", range, "must be two finite numbers");
  if (!(p.lo < p.hi)) fail("range", range, "must have lo < hi");
  if (p.scale == Scale::log10 && !(p.lo > 0.0))
    fail("range", range, "a log scale needs lo > 0 (the gene is log10 of the value)");
  // An integer parameter's value is the gene's value rounded: a range with no whole number in it
  // gives only values outside it (every evaluation invalid, or a setting never asked for).
  if (p.type == ParameterType::integer && std::ceil(p.lo) > std::floor(p.hi))
    fail("range", range, "an integer parameter's range must hold at least one whole number");
  if (!std::isfinite(p.default_value) || p.default_value < p.lo || p.default_value > p.hi)
    fail("default", fmt::format("{}", p.default_value), fmt::format("must be a number in the range {}", range));
  if (!std::isfinite(p.sigma) || p.sigma < 0.0)
    fail("sigma", fmt::format("{}", p.sigma), "must be a finite number >= 0 (gene units)");
}

std::vector<Parameter> parameters(const GaConfig& c) {
  std::vector<Parameter> out;
  Parameter theta;
  theta.name = "theta";
  theta.lo = c.bounds.theta_min;
  theta.hi = c.bounds.theta_max;
  theta.default_value = std::clamp(1.0, theta.lo, theta.hi);
  theta.sigma = c.sigma_theta;
  out.push_back(theta);
  Parameter rho;
  rho.name = "rho";
  rho.scale = c.rho_encoding == RhoEncoding::log10 ? Scale::log10 : Scale::linear;
  rho.lo = rho.scale == Scale::log10 ? std::pow(10.0, c.bounds.rho_gene_min) : c.bounds.rho_gene_min;
  rho.hi = rho.scale == Scale::log10 ? std::pow(10.0, c.bounds.rho_gene_max) : c.bounds.rho_gene_max;
  rho.gene_min = c.bounds.rho_gene_min;
  rho.gene_max = c.bounds.rho_gene_max;
  rho.default_value = std::clamp(600.0, rho.lo, rho.hi);
  rho.sigma = c.sigma_rho_gene;
  out.push_back(rho);
  out.insert(out.end(), c.extra_parameters.begin(), c.extra_parameters.end());
  return out;
}

std::size_t dimension(const GaConfig& c) { return 2 + c.extra_parameters.size(); }

std::vector<std::string> parameter_names(const GaConfig& c) {
  std::vector<std::string> names = {"theta", "rho"};
  for (const Parameter& p : c.extra_parameters) names.push_back(p.name);
  return names;
}

std::vector<double> genes(const Genotype& g) {
  std::vector<double> out = {g.theta, g.rho_gene};
  out.insert(out.end(), g.extra.begin(), g.extra.end());
  return out;
}

Genotype from_genes(std::span<const double> genes) {
  assert(genes.size() >= 2);
  Genotype g{genes[0], genes[1]};
  g.extra.assign(genes.begin() + 2, genes.end());
  return g;
}

fitness::Candidate decode(const Genotype& g, const GaConfig& c) {
  assert(g.extra.size() == c.extra_parameters.size());
  fitness::Candidate candidate = decode(g, c.rho_encoding);
  for (std::size_t i = 0; i < c.extra_parameters.size(); ++i) {
    const Parameter& p = c.extra_parameters[i];
    candidate.extra.push_back({p.name, p.value(g.extra[i])});
  }
  return candidate;
}

Genotype encode(const fitness::Candidate& candidate, const GaConfig& c) {
  Genotype g = encode(candidate, c.rho_encoding);
  for (const Parameter& p : c.extra_parameters) {
    double value = p.default_value;
    for (const fitness::Setting& s : candidate.extra)
      if (s.key == p.name) value = s.value;
    g.extra.push_back(p.gene(value));
  }
  return g;
}

Genotype clip(const Genotype& g, const GaConfig& c) {
  Genotype out = clip(g, c.bounds);
  for (std::size_t i = 0; i < out.extra.size() && i < c.extra_parameters.size(); ++i)
    out.extra[i] = clip(out.extra[i], c.extra_parameters[i].gene_lo(), c.extra_parameters[i].gene_hi());
  return out;
}

bool within(const Genotype& g, const GaConfig& c) {
  if (!within(g, c.bounds) || g.extra.size() != c.extra_parameters.size()) return false;
  for (std::size_t i = 0; i < g.extra.size(); ++i) {
    const Parameter& p = c.extra_parameters[i];
    if (!(g.extra[i] >= p.gene_lo() && g.extra[i] <= p.gene_hi())) return false;
  }
  return true;
}

Genotype default_genotype(const GaConfig& c) {
  std::vector<double> out;
  for (const Parameter& p : parameters(c)) out.push_back(clip(p.gene(p.default_value), p.gene_lo(), p.gene_hi()));
  return from_genes(out);
}

}  // namespace swarmtune::ga
