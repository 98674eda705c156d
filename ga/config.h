#pragma once
// The generational GA's configuration (paper, "Parameters tuning"; docs/simulator.md, "The GA's encoding").
// A plain value struct with the paper's defaults; validate() checks it once at the edge.
//
// Counts from fractions round to the nearest integer, halves up: with 64 genotypes the best
// 5% is 3.2 → 3 clones and the best 70% is 44.8 → 45 parents, the paper's 3 and 45.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ga/genotype.h"
#include "ga/objective.h"
#include "ga/space.h"

namespace swarmtune::ga {

struct GaConfig {
  int population = 64;
  int generations = 1000;         // generations evaluated, numbered 0 .. generations-1
  double elite_fraction = 0.05;   // best fraction cloned unchanged into the next generation
  double parent_fraction = 0.70;  // children's parents drawn uniformly from this best share
  // Per gene and per child, exclusive: re-drawn uniformly within bounds with reinit_probability,
  // otherwise Gaussian-mutated with mutation_probability, otherwise kept.
  double mutation_probability = 0.2;
  double reinit_probability = 0.07;
  double sigma_theta = 0.1;     // Gaussian σ on θ
  double sigma_rho_gene = 1.1;  // Gaussian σ on the ρ gene (decades under log10)
  RhoEncoding rho_encoding = RhoEncoding::log10;
  GeneBounds bounds;  // out-of-range genes are clipped to these
  // The run's answer: the best `reevaluate_top` distinct genotypes of the last generation are
  // re-evaluated on `held_out_trials` fresh trials per protocol variant, never used in training;
  // the best `hall_of_fame` of them by that re-evaluation are reported.
  int held_out_trials = 1000;
  int reevaluate_top = 10;
  int hall_of_fame = 5;
  // The [[parameters]] the run declares (ga/space.h): for the paper problem the settings searched
  // after θ and ρ, genes 2, 3, ... in this order (empty: the paper's 2-dimensional space); for a
  // program's problem (program_names) its whole space.
  std::vector<Parameter> declared{};
  // The problem is an external program's (--objective-command, ga/command_objective.h): its space
  // is `declared` alone, named freely (is_program_name), passed to it as --NAME VALUE, never
  // applied to a scenario; θ and ρ are not forced on it.
  bool program_names = false;
  // Which way the objective's value is better (ga/objective.h): every optimiser maximises, and a
  // minimised program's objective is handed to them negated (directed). Only a program's problem
  // may be minimised (the paper's fitness is a score to maximise). Written to [ga] only when
  // minimize, so files without it (every paper run) read as maximize and keep their bytes.
  Direction direction = Direction::maximize;
  // Points generation 0 starts from (evolve --from, [[ga.initial]] tables): each holds the value
  // of every parameter of the space, in its order (value units; a categorical's choice index), and
  // takes one of the first places of generation 0, whose rest is drawn uniformly as without them.
  // At most `population`. Written to [ga] only when there are some (the paper's bytes stay).
  std::vector<std::vector<double>> initial{};
};

// Throws std::invalid_argument: "ga.<field> = <value>: <what is allowed>".
void validate(const GaConfig& config);

// One value of a point given by name (a population file's cell, a key of a [[ga.initial]] table):
// as written (for messages), the number it is if it is one, the text it is if it may be a choice.
struct NamedValue {
  std::string name;
  std::string shown;
  std::optional<double> number;
  std::optional<std::string> choice;
};
// The point's values in the space's order. Throws std::invalid_argument "<where>: ..." naming the
// parameter, the value and what is allowed: an unknown or repeated name, a parameter with no
// value, a real or integer that is not a number in its range (an integer not whole), a categorical
// that is not one of its choices.
std::vector<double> named_point(const GaConfig& config, std::span<const NamedValue> given, const std::string& where);
// The same checks on a point's values (space order, value units); `where` names it in messages.
void check_point(const GaConfig& config, std::span<const double> values, const std::string& where);

int elite_count(const GaConfig& config);   // round(elite_fraction × population)
int parent_count(const GaConfig& config);  // round(parent_fraction × population)

// [ga] table with every field written out — followed, when the space has more than θ and ρ, by
// one [[parameters]] entry per extra parameter — and its inverse (unknown keys rejected, missing
// keys keep their defaults; a [[parameters]] array, see ga/space.h, declares the space).
// `source` names the text in error messages.
std::string to_toml(const GaConfig& config);
// A TOML float, shortest round-trip, always with a '.' or an exponent so that it reads back as a
// float (3 is written 3.0).
std::string toml_real(double value);
// `program_names`: the space is an external program's (--objective-command), so its
// parameters may have any name is_program_name() accepts, not only scenario settings.
GaConfig parse_ga_config(std::string_view toml_text, const std::string& source, bool program_names = false);

// One item of a comma-separated "NAME=VALUE[,NAME=VALUE...]" flag: the item as given (for
// messages), the name before the first '=' (the whole item if there is none), and the value if
// the rest is a finite number, consumed whole.
struct Assignment {
  std::string item, name;
  bool has_value = false;  // there is an '='
  std::optional<double> value;
};
std::vector<Assignment> split_assignments(std::string_view list);

// Sets the mutation σ of the named parameters from "NAME=SIGMA[,NAME=SIGMA...]" (theta and rho
// included; gene units), as given to --sigma. Throws std::invalid_argument naming `field`, the
// item and the parameters there are.
void apply_sigmas(GaConfig& config, std::string_view list, std::string_view field);

}  // namespace swarmtune::ga
