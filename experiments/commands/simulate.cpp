// swarmtune simulate: one run of the robot simulator; trace, poses and pictures.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/scenario_flags.h"
#include "sim/steps.h"
#include "sim/io.h"
#include "sim/render.h"
#include "sim/world.h"

namespace swarmtune::cli {
namespace {

struct SimulateArgs {
  ScenarioFlags scenario;
  std::uint64_t seed = 1;
  std::string out;  // "" = no trace file (nothing is written unless asked for)
  std::string poses;
  std::string svg;
  std::string html;
  double pose_period = 1.0;  // s
};

void run_simulate(const SimulateArgs& a) {
  // Every output is a regular file (or a new one), each named once, checked before the run.
  const std::pair<const char*, const std::string*> outputs[] = {
      {"--out", &a.out}, {"--poses", &a.poses}, {"--svg", &a.svg}, {"--html", &a.html}};
  for (std::size_t k = 0; k < std::size(outputs); ++k) {
    sim::require_output_file(*outputs[k].second, outputs[k].first);
    for (std::size_t m = 0; m < k; ++m)
      if (!outputs[k].second->empty() && *outputs[k].second == *outputs[m].second)
        throw std::invalid_argument(fmt::format("{} {}: also given to {}; each output needs its own file",
                                                outputs[k].first, *outputs[k].second, outputs[m].first));
  }
  // Two runs writing one file would each believe it was theirs: the second is refused while the
  // first runs. The lock file (OUTPUT.lock) goes when the run ends.
  std::vector<std::unique_ptr<sim::FileLock>> locks;
  for (const auto& [flag, path] : outputs)
    if (!path->empty())
      locks.push_back(std::make_unique<sim::FileLock>(
          *path + ".lock", fmt::format("{} {}: another swarmtune simulate is writing it", flag, *path),
          sim::FileLock::Release::remove_file));
  sim::Scenario scenario = resolve_scenario(a.scenario);
  check_flag("--pose-period", a.pose_period, scenario.control_step, scenario.duration,
             "s, from the control step to the run's duration");
  const bool want_poses = !a.poses.empty() || !a.svg.empty() || !a.html.empty();
  if (want_poses) {
    // Every pose is kept in memory until the run ends: refuse what would not fit.
    const long every = sim::checked_steps("--pose-period", a.pose_period, scenario.control_step);
    const double samples = std::floor(scenario.duration / scenario.control_step / static_cast<double>(every)) + 1.0;
    const double bytes = samples * scenario.robots * static_cast<double>(sizeof(sim::PoseSample));
    if (bytes > static_cast<double>(std::size_t{1} << 30))
      throw std::invalid_argument(
          fmt::format("--pose-period = {}: {} robots for {} s would need {:.3g} GB of poses in memory: at most 1 GiB; "
                      "lengthen --pose-period",
                      a.pose_period, scenario.robots, scenario.duration, bytes / 1e9));
  }
  std::vector<sim::PoseSample> poses;
  std::vector<sim::PlacedResource> placed;
  sim::RunOptions options;
  options.placed = &placed;
  if (want_poses) {
    options.pose_period = a.pose_period;
    options.poses = &poses;
  }
  fmt::print(stderr, "simulate: {} · {} robots · arena {} m · {} s at {} s steps · θ = {} · ρ = {} · seed {}\n",
             scenario.name, scenario.robots, scenario.arena_radius, scenario.duration, scenario.control_step,
             scenario.controller.theta, scenario.controller.rho, a.seed);
  const auto t0 = std::chrono::steady_clock::now();
  const sim::OccupancyTrace trace = sim::simulate(scenario, a.seed, options);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (!a.out.empty()) sim::write_file_atomic(a.out, sim::trace_to_csv(trace));
  if (!a.poses.empty()) sim::write_file_atomic(a.poses, sim::poses_to_csv(poses));
  sim::RunPicture picture{fmt::format("{} · θ = {} · ρ = {} · seed {}", scenario.name, scenario.controller.theta,
                                      scenario.controller.rho, a.seed),
                          scenario.arena_radius,
                          scenario.robot.body_radius,
                          placed,
                          std::move(poses),
                          scenario.robots};
  if (!a.svg.empty()) sim::write_file_atomic(a.svg, sim::render_svg(picture));
  if (!a.html.empty()) sim::write_file_atomic(a.html, sim::render_replay_html(picture, trace));

  const std::size_t last = trace.samples() - 1;
  std::string where = fmt::format("outside {}", trace.outside(last));
  for (int r = 0; r < trace.resources; ++r)
    where += fmt::format(", r{}{} ({} m) {}", r, r == trace.target ? " target" : "",
                         placed[static_cast<std::size_t>(r)].radius, trace.on(last, r));
  fmt::print("at t = {} s: {}\n", trace.times[last], where);
  std::string wrote;
  for (const std::string* file : {&a.out, &a.poses, &a.svg, &a.html})
    if (!file->empty()) wrote += (wrote.empty() ? "" : ", ") + *file;
  fmt::print("{} ({:.3f} s)\n",
             wrote.empty() ? std::string("wrote no files (--out trace.csv, --poses, --svg, --html ask for them)")
                           : "wrote " + wrote,
             wall);
}

}  // namespace

void add_simulate(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand("simulate", "one run of the robot simulator: occupancy trace, poses, pictures");
  add_scenario_flags(cmd, args->scenario);
  cmd->add_option("--seed", args->seed, "master seed of the run")->capture_default_str()->check(seed_validator());
  cmd->add_option("--out", args->out, "occupancy trace CSV (t,outside,r0,r1,...); none by default");
  cmd->add_option("--poses", args->poses, "every robot's pose CSV (t,robot,x,y,heading,state)");
  cmd->add_option("--svg", args->svg, "picture: arena, resources, robot trails, final positions");
  cmd->add_option("--html", args->html, "animated replay, one self-contained HTML page");
  cmd->add_option("--pose-period", args->pose_period, "s between recorded poses")->capture_default_str();
  cmd->callback([args] { run_simulate(*args); });
}

}  // namespace swarmtune::cli
