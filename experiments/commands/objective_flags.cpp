#include "experiments/commands/objective_flags.h"

#include <stdexcept>

#include <fmt/format.h>

#include <toml++/toml.h>

#include "ga/config_toml.h"
#include "sim/io.h"

namespace swarmtune::cli {

void add_objective_flags(CLI::App& command, ObjectiveFlags& flags) {
  command.add_option("--objective-command", flags.command,
                     "any program as the objective instead of the simulator: run as /bin/sh -c 'CMD --NAME V "
                     "[--NAME V ...] --seed S' with exactly the parameters of --space, its fitness (higher is better; "
                     "lower with --minimize) the last line of its stdout");
  command.add_option("--space", flags.space,
                     "with --objective-command (required): a TOML file whose [[parameters]] declare the program's "
                     "parameters (any names; real, integer, log-scaled or categorical; docs/parameters.md)");
  command.add_option("--objective-trials", flags.trials,
                     "with --objective-command: runs per evaluation, fitness their mean (default 1)");
  command.add_option("--objective-timeout", flags.timeout,
                     "with --objective-command: seconds a run may take before it is killed (default 600)");
  command.add_flag("--minimize", flags.minimize,
                   "with --objective-command: lower values are better (every optimiser minimises the program's "
                   "value; files show its own values); overrides the --space file's [ga] direction");
  command.add_flag("--maximize", flags.maximize, "with --objective-command: higher values are better (the default)");
}

void check_objective_flags(const ObjectiveFlags& flags, const ProtocolFlags& protocol, const CLI::App& command,
                           bool space_required) {
  const auto given = [&](const char* name) { return command.count(name) > 0; };
  if (flags.minimize && flags.maximize)
    throw std::invalid_argument("--minimize and --maximize: give one of them (the default is --maximize)");
  // An empty value would otherwise read as no program at all and tune the simulator instead.
  for (const auto& [name, value] : {std::pair{"--objective-command", &flags.command}, {"--space", &flags.space}})
    if (given(name) && value->empty())
      throw std::invalid_argument(
          fmt::format("{} = '': give {}", name,
                      std::string_view(name) == "--space" ? "the space's TOML file" : "the program to run"));
  if (!flags.given()) {
    for (const char* name : {"--space", "--objective-trials", "--objective-timeout"})
      if (given(name)) throw std::invalid_argument(fmt::format("{} needs --objective-command", name));
    // On a resume the stored run says whether it is a program's (evolve checks the direction
    // against it); otherwise a direction without a program is the paper's, which is maximised.
    if (flags.minimize && space_required)
      throw std::invalid_argument(
          "--minimize needs --objective-command: the paper's fitness is maximised (higher is better); a program's "
          "value may be minimised");
    return;
  }
  if (!protocol.protocol_path.empty())
    throw std::invalid_argument(
        fmt::format("PROTOCOL.toml ({}) and --objective-command: the program is the objective; give its "
                    "parameters with --space FILE",
                    protocol.protocol_path));
  validate(ga::CommandObjective{flags.command, flags.trials, flags.timeout, protocol.threads, protocol.seed});
  if (space_required && flags.space.empty())
    throw std::invalid_argument(
        "--objective-command needs --space FILE.toml: the program's parameters, one [[parameters]] entry each "
        "(name, range or choices; experiments/objective/space.toml is an example)");
  if (protocol.trials) throw std::invalid_argument("--trials and --objective-command: use --objective-trials");
  if (given("--engine")) throw std::invalid_argument("--engine and --objective-command: the program is the engine");
}

ga::GaConfig command_space(const ObjectiveFlags& flags) { return read_space_file(flags).space; }

SpaceFile read_space_file(const ObjectiveFlags& flags) {
  const std::string text = sim::read_file(flags.space, sim::kMaxSettingsBytes);
  const toml::table root = ga::parse_toml_table(text, flags.space);
  SpaceFile file;
  file.space = ga::ga_config_from_table(root, flags.space, /*program_names=*/true);
  ga::GaConfig& space = file.space;
  // A space file holds [ga] and [[parameters]] only: a misspelt table ([[parameter]]) would
  // otherwise leave the space empty or short without a word.
  for (const auto& [key, node] : root)
    if (key.str() != "ga" && key.str() != "parameters")
      throw std::invalid_argument(
          fmt::format("{}: unknown {} '{}': a space file holds [ga] and [[parameters]] entries only{}", flags.space,
                      node.is_array_of_tables() || node.is_table() ? "table" : "key", key.str(),
                      sim::did_you_mean(key.str(), {"ga", "parameters"})));
  if (space.declared.empty())
    throw std::invalid_argument(
        fmt::format("{}: declares no parameter: a program's space needs at least one [[parameters]] entry "
                    "(name, range or choices)",
                    flags.space));
  apply_direction_flags(flags, space);
  const toml::table* ga = root["ga"].as_table();
  file.sets_held_out_trials = ga != nullptr && ga->contains("held_out_trials");
  return file;
}

void apply_direction_flags(const ObjectiveFlags& flags, ga::GaConfig& config) {
  if (flags.minimize) config.direction = ga::Direction::minimize;
  if (flags.maximize) config.direction = ga::Direction::maximize;
}

ga::Objective program_objective(const ga::ProgramObjective& program, std::uint64_t seed, int threads,
                                sim::Stream purpose, int trials) {
  return ga::command_objective({program.command, trials, program.timeout, threads, seed, purpose, distributor()});
}

ga::Objective program_objective(const ObjectiveFlags& flags, std::uint64_t seed, int threads, sim::Stream purpose,
                                int trials) {
  return program_objective({flags.command, flags.trials, flags.timeout}, seed, threads, purpose, trials);
}

nlohmann::json objective_settings(const ObjectiveFlags& flags, ga::Direction direction) {
  if (!flags.given()) return nullptr;
  nlohmann::json settings = {
      {"command", flags.command},
      {"space", flags.space.empty() ? std::string() : sim::read_file(flags.space, sim::kMaxSettingsBytes)},
      {"trials", flags.trials},
      {"timeout", flags.timeout}};
  if (direction == ga::Direction::minimize) settings["direction"] = "minimize";
  return settings;
}

}  // namespace swarmtune::cli
