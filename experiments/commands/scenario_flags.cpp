#include "experiments/commands/scenario_flags.h"

#include "experiments/commands/common.h"

#include <stdexcept>

#include <fmt/format.h>

#include "sim/readings.h"

namespace swarmtune::cli {

void add_scenario_flags(CLI::App* cmd, ScenarioFlags& flags) {
  cmd->add_option("scenario", flags.path,
                  "scenario TOML file (default: the built-in Figure 4A scenario on the " +
                      std::string(sim::kDefaultReadings) + " readings)");
  cmd->add_option("--readings", flags.readings,
                  "a named set of readings and controller over the scenario's own: " + sim::readings_names() +
                      " (docs/simulator.md; default: the file's own, the built-in scenario's " +
                      std::string(sim::kDefaultReadings) + "); --theta and --rho apply after it");
  cmd->add_option("--theta", flags.theta, "override controller.theta, in [0, 1]");
  cmd->add_option("--rho", flags.rho, "override controller.rho, >= 0");
  cmd->add_option("--robots", flags.robots, "override the number of robots");
  cmd->add_option("--duration", flags.duration, "override the duration (s)");
}

sim::Scenario resolve_scenario(const ScenarioFlags& flags) {
  sim::Scenario s = flags.path.empty() ? sim::figure4a_scenario() : sim::load_scenario(flags.path);
  if (flags.readings) sim::apply_readings(s, *flags.readings, "--readings");
  else if (flags.path.empty()) sim::apply_readings(s, sim::kDefaultReadings);
  if (flags.theta) {
    check_flag("--theta", *flags.theta, 0.0, 1.0);
    s.controller.theta = *flags.theta;
  }
  if (flags.rho) {
    check_flag_at_least("--rho", *flags.rho, 0.0);
    s.controller.rho = *flags.rho;
  }
  if (flags.duration) {
    check_flag("--duration", *flags.duration, 1e-3, 1e9);
    s.duration = *flags.duration;
  }
  if (flags.robots) {
    check_int_flag("--robots", *flags.robots, 1, 100000);
    s.robots = *flags.robots;
  }
  try {
    sim::validate(s);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("scenario '{}' with the command-line overrides: {}",
                                            flags.path.empty() ? "built-in fig4a" : flags.path, e.what()));
  }
  return s;
}

}  // namespace swarmtune::cli
