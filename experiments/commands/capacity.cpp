// swarmtune capacity: how many robots a resource of each radius hosts when nobody decides to
// leave, measured in the simulator (sim/capacity.h), beside equation 2's S.

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <fmt/format.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/scenario_flags.h"
#include "sim/capacity.h"
#include "sim/io.h"

namespace swarmtune::cli {
namespace {

struct CapacityArgs {
  ScenarioFlags scenario;
  sim::CapacityOptions options;
  std::string out;  // --out: the table as CSV (empty: printed only)
};

void run_capacity(const CapacityArgs& a) {
  sim::require_output_file(a.out, "--out");
  const sim::Scenario scenario = resolve_scenario(a.scenario);
  check_int_flag("--runs", a.options.runs, 1, 100000);
  if (a.options.radii.size() > 127)
    throw std::invalid_argument(fmt::format("--radii: {} radii given; at most 127", a.options.radii.size()));
  for (std::size_t k = 0; k < a.options.radii.size(); ++k) {
    const double r = a.options.radii[k];
    if (!std::isfinite(r) || r <= 0.0 || r >= scenario.arena_radius)
      throw std::invalid_argument(
          fmt::format("--radii {}: each radius must be in (0, arena_radius = {}) m", r, scenario.arena_radius));
    for (std::size_t m = 0; m < k; ++m)
      if (a.options.radii[m] == r)  // the CSV would hold two rows for one radius
        throw std::invalid_argument(
            fmt::format("--radii: {} is given twice (items {} and {}); each radius once", r, m + 1, k + 1));
  }
  fmt::print(
      "capacity: {} · {} robots · arena radius {} m · {} s · θ = 0 (nobody decides to leave) · {} runs per "
      "radius and start · seed {}\n",
      scenario.name, scenario.robots, scenario.arena_radius, scenario.duration, a.options.runs, a.options.seed);
  fmt::print(
      "  filled: robots on the resource at the end when the group starts off it (joining a crowd);\n"
      "  kept: robots still on it at the end when the group starts on it; S: equation 2's capacity, "
      "N·(r/r_target)²\n\n");
  std::fflush(stdout);
  const auto rows = sim::measure_capacity(scenario, a.options);
  fmt::print("{:>8} {:>8} {:>7} {:>9} {:>8} {:>8} {:>8} {:>7}\n", "radius", "filled", "sd", "min–max", "kept", "events",
             "D", "S");
  for (const auto& r : rows)
    fmt::print("{:>8.3f} {:>8.2f} {:>7.2f} {:>9} {:>8.2f} {:>8.2f} {:>8.3f} {:>7.2f}\n", r.radius, r.filled,
               r.filled_sd, fmt::format("{}–{}", r.filled_min, r.filled_max), r.kept, r.mean_events, r.mean_density,
               r.model_s);
  if (!a.out.empty()) {
    sim::write_file_atomic(a.out, sim::capacity_to_csv(rows));
    fmt::print("\nwrote {}\n", a.out);
  }
}

}  // namespace

void add_capacity(CLI::App& app) {
  auto args = std::make_shared<CapacityArgs>();
  CLI::App* cmd = app.add_subcommand(
      "capacity", "robots a resource of each radius hosts when nobody leaves (θ = 0), beside equation 2's S");
  add_scenario_flags(cmd, args->scenario);
  cmd->add_option("--radii", args->options.radii, "radii to measure, m (default: the scenario's resources)")
      ->delimiter(',');
  cmd->add_option("--runs", args->options.runs, "independent runs per radius and start")->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "master seed")->capture_default_str()->check(seed_validator());
  cmd->add_option("--out,--csv", args->out, "also write the table as CSV into this file (--csv: the older spelling)");
  cmd->callback([args] { run_capacity(*args); });
}

}  // namespace swarmtune::cli
