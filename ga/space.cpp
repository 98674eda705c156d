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
std::string_view to_string(ParameterType type) {
  switch (type) {
    case ParameterType::integer: return "integer";
    case ParameterType::categorical: return "categorical";
    case ParameterType::real: break;
  }
  return "real";
}

double Parameter::gene_lo() const {
  if (gene_min) return *gene_min;
  if (type == ParameterType::categorical) return 0.0;
  return scale == Scale::log10 ? std::log10(lo) : lo;
}
double Parameter::gene_hi() const {
  if (gene_max) return *gene_max;
  if (type == ParameterType::categorical) return static_cast<double>(choices.size());
  return scale == Scale::log10 ? std::log10(hi) : hi;
}

double Parameter::value(double g) const {
  if (type == ParameterType::categorical) {
    const double last = static_cast<double>(choices.size()) - 1.0;
    return std::isfinite(g) ? std::clamp(std::floor(g), 0.0, last) : 0.0;
  }
  double v = scale == Scale::log10 ? std::pow(10.0, g) : g;
  if (type == ParameterType::integer) v = std::round(v);
  return v;
}

// A categorical's index maps to the middle of its gene interval, so value(gene(i)) == i.
double Parameter::gene(double v) const {
  if (type == ParameterType::categorical) return v + 0.5;
  return scale == Scale::log10 ? std::log10(v) : v;
}

std::string Parameter::text(double v) const {
  if (type == ParameterType::categorical) {
    const auto i = static_cast<std::size_t>(value(gene(v)));
    return i < choices.size() ? choices[i] : std::string();
  }
  return fmt::format("{:.17g}", v);
}

double Parameter::start_value() const {
  if (default_value) return *default_value;
  if (type == ParameterType::categorical) return 0.0;
  return value(0.5 * (gene_lo() + gene_hi()));
}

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
  // seed is the engine's own argument; the others are keys of the files a run writes beside the
  // parameters (evaluations.jsonl, best.json, the CSVs), which a parameter of that name would
  // overwrite or make ambiguous.
  static constexpr std::string_view kReserved[] = {
      "seed",        "phase",  "generation", "index",  "round",      "fitness",      "training_fitness",
      "simulations", "valid",  "error",      "rank",   "clone",      "ci",           "trials",
      "cumulative",  "engine", "optimiser",  "repeat", "checkpoint", "hall_of_fame", "held_out"};
  for (std::string_view reserved : kReserved)
    if (name == reserved) return false;
  return true;
}

bool is_plain_choice(std::string_view choice) {
  return !choice.empty() && choice.size() <= 256 && std::all_of(choice.begin(), choice.end(), [](char ch) {
    const auto u = static_cast<unsigned char>(ch);
    return u > 0x20 && u != 0x7f && ch != '\'' && ch != '"' && ch != '\\';
  });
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
  if (p.type == ParameterType::categorical) {
    if (!program_names)
      fail("type", "\"categorical\"", "a scenario setting is a number: categorical parameters are a program's");
    if (p.choices.empty() || p.choices.size() > kMaxChoices)
      fail("choices", fmt::format("{} choices", p.choices.size()),
           fmt::format("a categorical needs 1 to {} choices", kMaxChoices));
    for (std::size_t i = 0; i < p.choices.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (p.choices[i] == p.choices[j])
          fail(fmt::format("choices[{}]", i), fmt::format("\"{}\"", p.choices[i]), "each choice once");
    if (p.default_value && !(*p.default_value >= 0.0 && *p.default_value < static_cast<double>(p.choices.size())))
      fail("default", fmt::format("{}", *p.default_value), "must be one of the choices");
    if (!std::isfinite(p.sigma) || p.sigma < 0.0)
      fail("sigma", fmt::format("{}", p.sigma), "must be a finite number >= 0 (gene units)");
    return;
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
  if (!program_names && !p.default_value)
    fail("default", "(missing)", "a scenario setting needs the value it keeps when it is not searched");
  if (p.default_value && (!std::isfinite(*p.default_value) || *p.default_value < p.lo || *p.default_value > p.hi))
    fail("default", fmt::format("{}", *p.default_value), fmt::format("must be a number in the range {}", range));
  if (!std::isfinite(p.sigma) || p.sigma < 0.0)
    fail("sigma", fmt::format("{}", p.sigma), "must be a finite number >= 0 (gene units)");
}

bool is_paper_space(const GaConfig& c) { return !c.program_names; }

std::vector<Parameter> parameters(const GaConfig& c) {
  if (!is_paper_space(c)) return c.declared;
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
  out.insert(out.end(), c.declared.begin(), c.declared.end());
  return out;
}

std::size_t dimension(const GaConfig& c) { return (is_paper_space(c) ? 2 : 0) + c.declared.size(); }

std::vector<std::string> parameter_names(const GaConfig& c) {
  std::vector<std::string> names;
  if (is_paper_space(c)) names = {"theta", "rho"};
  for (const Parameter& p : c.declared) names.push_back(p.name);
  return names;
}

Genotype from_genes(std::span<const double> genes) { return Genotype{{genes.begin(), genes.end()}}; }

fitness::Candidate decode(const Genotype& g, const GaConfig& c) {
  assert(g.genes.size() == dimension(c));
  fitness::Candidate candidate;
  std::size_t first = 0;
  if (is_paper_space(c)) {
    candidate.theta = g.genes[0];
    candidate.rho = c.rho_encoding == RhoEncoding::log10 ? std::pow(10.0, g.genes[1]) : g.genes[1];
    first = 2;
  }
  for (std::size_t i = 0; i < c.declared.size(); ++i) {
    const Parameter& p = c.declared[i];
    const double value = p.value(g.genes[first + i]);
    fitness::Setting setting{p.name, value};
    if (p.type == ParameterType::categorical) setting.text = p.text(value);
    candidate.extra.push_back(std::move(setting));
  }
  return candidate;
}

Genotype encode(const fitness::Candidate& candidate, const GaConfig& c) {
  Genotype g;
  if (is_paper_space(c)) {
    g.genes.push_back(candidate.theta);
    g.genes.push_back(c.rho_encoding == RhoEncoding::log10 ? std::log10(candidate.rho) : candidate.rho);
  }
  for (const Parameter& p : c.declared) {
    double value = p.start_value();
    for (const fitness::Setting& s : candidate.extra)
      if (s.key == p.name) value = s.value;
    g.genes.push_back(p.gene(value));
  }
  return g;
}

Genotype clip(const Genotype& g, const GaConfig& c) {
  Genotype out = g;
  const std::vector<Parameter> space = parameters(c);
  for (std::size_t i = 0; i < out.genes.size() && i < space.size(); ++i)
    out.genes[i] = clip(out.genes[i], space[i].gene_lo(), space[i].gene_hi());
  return out;
}

bool within(const Genotype& g, const GaConfig& c) {
  const std::vector<Parameter> space = parameters(c);
  if (g.genes.size() != space.size()) return false;
  for (std::size_t i = 0; i < g.genes.size(); ++i)
    if (!(g.genes[i] >= space[i].gene_lo() && g.genes[i] <= space[i].gene_hi())) return false;
  return true;
}

std::vector<double> values(const Genotype& g, const GaConfig& c) {
  const std::vector<Parameter> space = parameters(c);
  std::vector<double> out;
  for (std::size_t i = 0; i < space.size() && i < g.genes.size(); ++i) {
    // The paper's θ is its gene unrounded, ρ exactly 10^g: what decode gives.
    out.push_back(space[i].value(g.genes[i]));
  }
  return out;
}

std::string point_text(const fitness::Candidate& candidate, const GaConfig& config) {
  std::string out =
      is_paper_space(config) ? fmt::format("theta {:.4f}, rho {:.5g}", candidate.theta, candidate.rho) : std::string();
  for (const fitness::Setting& s : candidate.extra)
    out += fmt::format("{}{} {}", out.empty() ? "" : ", ", s.key,
                       s.text.empty() ? fmt::format("{:.5g}", s.value) : s.text);
  return out;
}

std::string answer_text(const fitness::Candidate& candidate, const GaConfig& config) {
  std::string out = is_paper_space(config) ? fmt::format("theta = {:.4f}, rho = {:.5g} (log10 rho = {:.3f})",
                                                         candidate.theta, candidate.rho, std::log10(candidate.rho))
                                           : std::string();
  for (const fitness::Setting& s : candidate.extra)
    out += fmt::format("{}{} = {}", out.empty() ? "" : ", ", s.key,
                       s.text.empty() ? fmt::format("{:.5g}", s.value) : s.text);
  return out;
}

}  // namespace swarmtune::ga
