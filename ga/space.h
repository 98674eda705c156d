#pragma once
// The search space of a problem as data (docs/parameters.md). A space is a list of named
// parameters, each with a type, a range (or choices), a scale and the GA's mutation σ; a genotype
// (ga/genotype.h) holds one gene per parameter, in the space's order.
//
// Two kinds of problem declare their space here:
//   - the paper problem (the simulator and the paper's fitness): θ and ρ always come first, gene 0
//     and gene 1, configured by GaConfig's fields (bounds, sigma_theta, sigma_rho_gene,
//     rho_encoding) so that the paper's runs keep every byte they wrote; then any scenario setting
//     (sim::setting_keys()) a [[parameters]] entry adds. An entry named theta or rho re-declares
//     the paper's gene (range, scale for ρ, sigma) instead of adding one.
//   - a program's problem (--objective-command, GaConfig::program_names): the space is exactly
//     its [[parameters]], in declared order, any names is_program_name() accepts (theta and rho
//     among them, as ordinary parameters); the program gets exactly these and --seed.
// A [[parameters]] array in a protocol file, a --space file or an evolve config.toml declares
// them (parse_ga_config reads it):
//
//   [[parameters]]
//   name = "mean_run_duration"   # a sim::setting_keys() key, or any name for a program
//   type = "real"                # "real" (the default), "integer" (rounded) or "categorical"
//   range = [1.0, 20.0]          # value units, lo < hi, finite (not for a categorical)
//   choices = ["a", "b"]         # a categorical's values, passed to a program as given
//   scale = "linear"             # or "log": the gene is log10 of the value (needs lo > 0)
//   default = 5.0                # in range (a choice for a categorical); where a start point is
//   sigma = 1.9                  # GA mutation σ in gene units (default: 0.1 × the gene range)
//
// A categorical parameter's gene is a real in [0, k] for its k choices; its value is the choice
// floor(gene) (k itself meaning the last), so a uniform gene gives every choice the same chance.
// The GA re-draws a categorical gene uniformly when it mutates it (an index has no neighbours);
// the other optimisers search the same relaxed index.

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
enum class ParameterType { real, integer, categorical };
std::string_view to_string(Scale scale);
std::string_view to_string(ParameterType type);

struct Parameter {
  std::string name;  // a sim::setting_keys() key, or a program's parameter name
  ParameterType type = ParameterType::real;
  double lo = 0.0, hi = 1.0;  // value units, as declared (a categorical: 0 and its choice count)
  Scale scale = Scale::linear;
  std::vector<std::string> choices{};     // a categorical's values, in declared order
  std::optional<double> default_value{};  // value units (a categorical: the choice's index)
  double sigma = 0.1;                     // GA mutation σ, gene units
  // Set for the ρ of parameters(config): its configured gene bounds exactly, which a round trip
  // through 10^g and log10 could move by an ulp.
  std::optional<double> gene_min{}, gene_max{};
  // Gene units: lo, hi under linear; log10 lo, log10 hi under log; 0 and k for k choices.
  double gene_lo() const;
  double gene_hi() const;
  double value(double gene) const;  // the value of a gene (integer: rounded; categorical: the index)
  double gene(double value) const;
  // A value as a program reads it and files show it: a categorical's choice, else %.17g.
  std::string text(double value) const;
  // The default, or else the middle of the range (a categorical: its first choice).
  double start_value() const;
};

// Every parameter included; the cap keeps files and NLopt's dimension sane.
inline constexpr std::size_t kMaxParameters = 64;
// A categorical's choices: at most this many, each 1 to 256 bytes of printable text.
inline constexpr std::size_t kMaxChoices = 1000;

// The scenario settings other than theta and rho that a parameter may name, comma-separated (for
// messages and help texts).
std::string extra_setting_keys();

// Why a real range is refused for a time the scenario counts in whole control steps (decision_period,
// avoid_duration, back_timeout) or a switch (leave_per_second, count_walls): the "allowed" part of
// both refusals (the table parser's and validate's).
std::string real_step_time_refusal(const std::string& name);

// Throws std::invalid_argument "<field>.<key> = <value>: <what is allowed>" for a declared
// parameter (for the paper problem, not theta or rho): unknown key, non-finite or empty range,
// log scale with lo <= 0, default outside the range, negative σ, a categorical without choices.
void validate(const Parameter& parameter, const std::string& field, bool program_names = false);
// A categorical's choice is one word of a program's command line and one cell of
// evaluations.csv: 1 to 256 printable characters, no blanks, quotes or backslashes
// (kChoiceRule says so in a refusal).
bool is_plain_choice(std::string_view choice);
inline constexpr std::string_view kChoiceRule =
    "a choice is 1 to 256 printable characters, no blanks, quotes or backslashes";
// A parameter name an external program may take as --NAME: 1 to 64 letters, digits, '_' and '-',
// starting with a letter; not seed (which the engine passes) nor a key the run's files write beside
// the parameters (phase, generation, index, round, fitness, simulations, valid, ...).
bool is_program_name(std::string_view name);
inline constexpr const char* kProgramNameRule =
    "a program's parameter name: 1 to 64 letters, digits, '_' and '-', starting with a letter; not seed "
    "(always passed) nor a key of the run's files (phase, generation, index, round, fitness, training_fitness, "
    "simulations, valid, error, rank, clone, ci, trials, cumulative, engine, optimiser, repeat, checkpoint, "
    "hall_of_fame, held_out)";

// Every parameter of the space: for the paper problem θ and ρ first (their ranges and σ from the
// config's fields; their defaults are the paper's θ = 1, ρ = 600, clipped into range), then the
// declared ones; for a program's problem the declared ones alone.
std::vector<Parameter> parameters(const GaConfig& config);
std::size_t dimension(const GaConfig& config);
// The column/key name of gene i in files: the parameters' names (for the paper "theta", "rho"
// (the value), then the declared names).
std::vector<std::string> parameter_names(const GaConfig& config);
// Whether the space is the paper problem's (θ and ρ genes 0 and 1, n, s, d, c in the files).
bool is_paper_space(const GaConfig& config);

Genotype from_genes(std::span<const double> genes);

// A genotype's candidate: for the paper problem θ, ρ and every declared setting by name; for a
// program every parameter by name in `extra` (θ and ρ unused), each with its text.
fitness::Candidate decode(const Genotype& genotype, const GaConfig& config);
// Settings are matched by name; a missing one takes its parameter's start_value().
Genotype encode(const fitness::Candidate& candidate, const GaConfig& config);
Genotype clip(const Genotype& genotype, const GaConfig& config);
bool within(const Genotype& genotype, const GaConfig& config);
// The values of a genotype, space order (what files and progress lines show).
std::vector<double> values(const Genotype& genotype, const GaConfig& config);
// A candidate as progress lines show it: the paper's "theta 0.6100, rho 1.2e+05" (then any
// declared setting), a program's parameters by name ("x 0.5, kind fast").
std::string point_text(const fitness::Candidate& candidate, const GaConfig& config);
// A candidate as a command's answer line shows it: the paper's "theta = 0.6100, rho = 1.2e+05
// (log10 rho = 5.079)" (then any declared setting), a program's "x = 0.5, kind = fast".
std::string answer_text(const fitness::Candidate& candidate, const GaConfig& config);

}  // namespace swarmtune::ga
