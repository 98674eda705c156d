// swarmtune calibrate: how the density estimate D responds to the number of robots on a resource.

#include <cstdio>

#include <fmt/format.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/scenario_flags.h"
#include "sim/calibrate.h"
#include "sim/io.h"

namespace swarmtune::cli {
namespace {

struct CalibrateArgs {
  ScenarioFlags scenario;
  sim::CalibrationOptions options;
  std::string out;  // --out: the table as CSV (empty: printed only)
};

void run_calibrate(const CalibrateArgs& a) {
  sim::require_output_file(a.out, "--out");
  const sim::Scenario scenario = resolve_scenario(a.scenario);
  check_int_flag("--windows", a.options.windows, 1, 100000);
  check_int_flag("--runs", a.options.runs, 1, 100000);
  const auto& c = scenario.controller;
  fmt::print("calibrate: {} · k = 1..{} robots confined to each resource (θ = 0 while measuring)\n", scenario.name,
             scenario.robots);
  fmt::print(
      "  window {} s · avoidance manoeuvre {} s · e_max = {:g} events · density mode {} · "
      "{} windows × {} runs per row · Q uses θ = {}, ρ = {}\n",
      c.decision_period, c.avoid_duration, c.decision_period / c.avoid_duration,
      c.density == sim::DensityMode::events_max ? "events_max" : "fixed_reference", a.options.windows, a.options.runs,
      c.theta, c.rho);
  const auto rows = sim::calibrate(scenario, a.options);
  int last_resource = -1;
  for (const auto& r : rows) {
    if (r.resource != last_resource) {
      fmt::print("\nresource r{} (radius {} m{})\n", r.resource, r.radius,
                 scenario.resources[static_cast<std::size_t>(r.resource)].target ? ", target" : "");
      fmt::print("{:>4} {:>10} {:>8} {:>8} {:>7} {:>10}\n", "k", "robots/m²", "events", "sd", "D", "Q(D)");
      last_resource = r.resource;
    }
    fmt::print("{:>4} {:>10.1f} {:>8.2f} {:>8.2f} {:>7.3f} {:>10.4g}\n", r.robots, r.robots_per_m2, r.mean_events,
               r.sd_events, r.mean_density, r.leave_q);
  }
  if (!a.out.empty()) {
    sim::write_file_atomic(a.out, sim::calibration_to_csv(rows));
    fmt::print("\nwrote {}\n", a.out);
  }
}

}  // namespace

void add_calibrate(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* cmd =
      app.add_subcommand("calibrate", "mean collision events and D per window for k = 1..N robots on each resource");
  add_scenario_flags(cmd, args->scenario);
  cmd->add_option("--windows", args->options.windows, "decision windows measured per run")->capture_default_str();
  cmd->add_option("--runs", args->options.runs, "independent runs per row")->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "master seed")->capture_default_str()->check(seed_validator());
  cmd->add_option("--out,--csv", args->out, "also write the table as CSV into this file (--csv: the older spelling)");
  cmd->callback([args] { run_calibrate(*args); });
}

}  // namespace swarmtune::cli
