#pragma once
// The flags shared by the commands that take one scenario (simulate, calibrate).

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "sim/scenario.h"

namespace swarmtune::cli {

struct ScenarioFlags {
  std::string path;                     // empty: the built-in Figure 4A scenario
  std::optional<std::string> readings;  // a preset of sim/readings.h, applied over the scenario
  std::optional<double> theta, rho;
  std::optional<int> robots;
  std::optional<double> duration;
};

void add_scenario_flags(CLI::App* cmd, ScenarioFlags& flags);
// Loads (or builds in) the scenario, applies the overrides and validates the result; a bad
// override is reported under its flag's name.
sim::Scenario resolve_scenario(const ScenarioFlags& flags);

}  // namespace swarmtune::cli
