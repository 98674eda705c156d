#pragma once
// The search space as data (docs/parameters.md). A space is a list of parameters, each a scenario key
// the simulator exposes (sim::setting_keys(): theta, rho, decision_period, mean_run_duration,
// ir_threshold, ...), with a type, a range, a scale and the GA's mutation σ. A genotype holds one
// gene per parameter: the value itself under a linear scale, log10 of it under a log scale.
//
// The paper's space is built in and always comes first: gene 0 is θ, gene 1 is the ρ gene, both
// configured by GaConfig's fields (bounds, sigma_theta, sigma_rho_gene, rho_encoding), so that the
// paper's runs keep every byte they wrote before. Further parameters follow in declared order
// (GaConfig::extra_parameters). A [[parameters]] array in a protocol file or an evolve config.toml
// declares them (parse_ga_config reads it):
//
//   [[parameters]]
//   name = "mean_run_duration"   # a sim::setting_keys() key
//   type = "real"                # or "integer" (the value is rounded to the nearest integer)
//   range = [1.0, 20.0]          # value units, lo < hi, finite
//   scale = "linear"             # or "log": the gene is log10 of the value (needs lo > 0)
//   default = 5.0                # in range; a landscape slice holds the parameter here
//   sigma = 1.9                  # GA mutation σ in gene units (default: 0.1 × the gene range)
//
// An entry named theta or rho re-declares the paper's gene (range, scale for ρ, sigma) instead of
// adding one; it takes no `type` other than "real" and no `default`.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fitness/evaluator.h"
#include "ga/genotype.h"

namespace swarmtune::ga {

struct GaConfig;

enum class Scale { linear, log10 };
enum class ParameterType { real, integer };
std::string_view to_string(Scale scale);
std::string_view to_string(ParameterType type);

struct Parameter {
  std::string name;  // a sim::setting_keys() key
  ParameterType type = ParameterType::real;
  double lo = 0.0, hi = 1.0;  // value units, as declared
  Scale scale = Scale::linear;
  double default_value = 0.0;  // value units
  double sigma = 0.1;          // GA mutation σ, gene units
  // Set for the ρ of parameters(config): its configured gene bounds exactly, which a round trip
  // through 10^g and log10 could move by an ulp.
  std::optional<double> gene_min{}, gene_max{};
  // Gene units: lo, hi under linear; log10 lo, log10 hi under log.
  double gene_lo() const;
  double gene_hi() const;
  double value(double gene) const;  // the scenario value of a gene (integer: rounded)
  double gene(double value) const;
};

// θ and ρ included; the cap keeps files and NLopt's dimension sane.
inline constexpr std::size_t kMaxParameters = 64;

// The scenario settings other than theta and rho that a parameter may name, comma-separated (for
// messages and help texts).
std::string extra_setting_keys();

// Why a real range is refused for a time the scenario counts in whole control steps (decision_period,
// avoid_duration, back_timeout) or a switch (leave_per_second, count_walls): the "allowed" part of
// both refusals (the table parser's and validate's).
std::string real_step_time_refusal(const std::string& name);

// Throws std::invalid_argument "<field>.<key> = <value>: <what is allowed>" for an extra
// parameter (not theta or rho): unknown key, non-finite or empty range, log scale with lo <= 0,
// default outside the range, negative σ.
void validate(const Parameter& parameter, const std::string& field, bool program_names = false);
// A parameter name an external program may take as --NAME: 1 to 64 letters, digits, '_' and '-',
// starting with a letter; not theta or rho (the paper's genes, always passed) nor seed.
bool is_program_name(std::string_view name);
inline constexpr const char* kProgramNameRule =
    "a program's parameter name: 1 to 64 letters, digits, '_' and '-', starting with a letter; not theta, rho "
    "(always passed) or seed";

// Every parameter of the space, θ and ρ first (their ranges and σ from the config's fields; their
// defaults are the paper's θ = 1, ρ = 600, clipped into range).
std::vector<Parameter> parameters(const GaConfig& config);
std::size_t dimension(const GaConfig& config);
std::vector<std::string> parameter_names(const GaConfig& config);
// The column/key name of gene i in files: "theta", "rho" (the value), then the extra names.

// The genes in space order, and back (genes.size() must be dimension(config)).
std::vector<double> genes(const Genotype& genotype);
Genotype from_genes(std::span<const double> genes);

// N-dimensional forms of genotype.h's: θ and ρ as before, every extra gene through its parameter.
fitness::Candidate decode(const Genotype& genotype, const GaConfig& config);
// Extra settings are matched by name; a missing one takes its parameter's default.
Genotype encode(const fitness::Candidate& candidate, const GaConfig& config);
Genotype clip(const Genotype& genotype, const GaConfig& config);
bool within(const Genotype& genotype, const GaConfig& config);
// Every parameter at its default, in gene units.
Genotype default_genotype(const GaConfig& config);

}  // namespace swarmtune::ga
