#include "experiments/commands/objective_flags.h"

#include <stdexcept>

#include <fmt/format.h>

#include "sim/io.h"

namespace swarmtune::cli {

void add_objective_flags(CLI::App& command, ObjectiveFlags& flags) {
  command.add_option("--objective-command", flags.command,
                     "any program as the objective instead of the simulator: run as /bin/sh -c 'CMD --theta T --rho R "
                     "[--NAME V ...] --seed S', its fitness (higher is better) the last line of its stdout");
  command.add_option("--space", flags.space,
                     "with --objective-command: a TOML file whose [[parameters]] add the program's further "
                     "parameters (any names; docs/parameters.md for the keys)");
  command.add_option("--objective-trials", flags.trials,
                     "with --objective-command: runs per evaluation, fitness their mean (default 1)");
  command.add_option("--objective-timeout", flags.timeout,
                     "with --objective-command: seconds a run may take before it is killed (default 600)");
}

void check_objective_flags(const ObjectiveFlags& flags, const ProtocolFlags& protocol, const CLI::App& command) {
  const auto given = [&](const char* name) { return command.count(name) > 0; };
  if (!flags.given()) {
    for (const char* name : {"--space", "--objective-trials", "--objective-timeout"})
      if (given(name)) throw std::invalid_argument(fmt::format("{} needs --objective-command", name));
    return;
  }
  if (!protocol.protocol_path.empty())
    throw std::invalid_argument(
        fmt::format("PROTOCOL.toml ({}) and --objective-command: the program is the objective; give its further "
                    "parameters with --space FILE",
                    protocol.protocol_path));
  if (protocol.trials) throw std::invalid_argument("--trials and --objective-command: use --objective-trials");
  if (given("--engine")) throw std::invalid_argument("--engine and --objective-command: the program is the engine");
  validate(ga::CommandObjective{flags.command, flags.trials, flags.timeout, protocol.threads, protocol.seed});
}

ga::GaConfig command_space(const ObjectiveFlags& flags) {
  if (flags.space.empty()) return {};
  return ga::parse_ga_config(sim::read_file(flags.space, sim::kMaxSettingsBytes), flags.space,
                             /*program_names=*/true);
}

ga::Objective program_objective(const ga::ProgramObjective& program, std::uint64_t seed, int threads,
                                sim::Stream purpose, int trials) {
  return ga::command_objective({program.command, trials, program.timeout, threads, seed, purpose, distributor()});
}

ga::Objective program_objective(const ObjectiveFlags& flags, std::uint64_t seed, int threads, sim::Stream purpose,
                                int trials) {
  return program_objective({flags.command, flags.trials, flags.timeout}, seed, threads, purpose, trials);
}

nlohmann::json objective_settings(const ObjectiveFlags& flags) {
  if (!flags.given()) return nullptr;
  return {{"command", flags.command},
          {"space", flags.space.empty() ? std::string() : sim::read_file(flags.space, sim::kMaxSettingsBytes)},
          {"trials", flags.trials},
          {"timeout", flags.timeout}};
}

}  // namespace swarmtune::cli
