#pragma once
// An evaluation protocol: scenario variants, each with a trial count, and the choice rule.

#include <string>
#include <string_view>
#include <vector>

#include "fitness/choice.h"
#include "sim/scenario.h"

namespace swarmtune::fitness {

struct Variant {
  std::string name;
  sim::Scenario scenario;
  int trials = 50;
};

struct Protocol {
  std::string name = "paper";
  std::vector<Variant> variants;
  ChoiceRule choice;
  bool common_random_numbers = true;  // all genotypes of one generation see the same trials
};

// The paper's: 10 robots, target 0.25 m; 50 trials with a 0.3 m resource, 50 with a 0.2 m one,
// on the calibrated readings with their θ = 1 and ρ* (sim/readings.h); every command's default.
Protocol paper_protocol();
// The same protocol on the present readings with the paper's θ = 1, ρ = 600: what the built-in
// protocol was before the calibration (experiments/protocols/paper_present.toml).
Protocol paper_present_protocol();
// The TOML text paper_protocol() is parsed from (the same as experiments/protocols/paper.toml).
std::string_view paper_protocol_toml();
// Top level: name, common_random_numbers; [choice] quorum, episode; [scenario] the base scenario
// (the keys of a scenario file); [[variants]] name, trials and any scenario keys, which override
// the base (tables merge key by key, arrays such as `resources` replace). Each variant's merged
// table goes through sim::parse_scenario, so scenario checks live in one place. Unknown keys are
// rejected naming the key; `source` names the file in error messages.
Protocol parse_protocol(std::string_view toml_text, const std::string& source);
// The same, also accepting (and ignoring) the [ga] and [run] tables of an evolve run's
// config.toml, which ga::parse_run_config reads. parse_protocol refuses them with a message
// that says where they belong.
Protocol parse_run_protocol(std::string_view toml_text, const std::string& source);
Protocol load_protocol(const std::string& path);
std::string protocol_to_toml(const Protocol& protocol);
// protocol_to_toml's text for people (config.toml): every number written shortest round-trip
// (0.1, not 0.10000000000000001), the same values. protocol_to_toml itself keeps toml++'s
// 17-digit form, which checkpoints and landscape metadata store and compare.
std::string readable_numbers(std::string_view toml_text);
void validate(const Protocol& protocol);
// Every variant's trial count set to `trials` (> 0).
void override_trials(Protocol& protocol, int trials);
int total_trials(const Protocol& protocol);

}  // namespace swarmtune::fitness
