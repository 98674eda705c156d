#include "sim/calibrate.h"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "sim/rng.h"
#include "sim/world.h"

namespace swarmtune::sim {

std::vector<CalibrationRow> calibrate(const Scenario& scenario, const CalibrationOptions& options) {
  validate(scenario);
  std::vector<CalibrationRow> rows;
  for (std::size_t res = 0; res < scenario.resources.size(); ++res) {
    // The resource alone, at the arena's centre, present from the start; nobody leaves by choice.
    Scenario alone = scenario;
    Resource r = scenario.resources[res];
    r.x = 0.0;
    r.y = 0.0;
    r.appears_at = 0.0;
    alone.resources = {r};
    alone.controller.theta = 0.0;
    const double area = std::numbers::pi * r.radius * r.radius;
    // Robots that fit on the resource (the same packing bound as the arena's).
    const int fit = robots_that_fit(r.radius - scenario.robot.body_radius, scenario.robot.body_radius);
    for (int k = 1; k <= std::min(scenario.robots, fit); ++k) {
      alone.robots = k;
      double sum_e = 0.0, sum_e2 = 0.0, sum_d = 0.0;
      long windows = 0;
      for (int run = 0; run < options.runs; ++run) {
        const std::uint64_t seed =
            derive_seed(options.seed, {res, static_cast<std::uint64_t>(k), static_cast<std::uint64_t>(run)});
        Rng placement(derive_seed(seed, {stream_id(Stream::placement)}));
        Rng rng(derive_seed(seed, {stream_id(Stream::robot)}));
        const World world = make_world(alone, placement);
        Swarm swarm = make_swarm_on_resource(world, 0, k, placement, rng);
        // One window of warm-up so the first counted window starts from a mixed state.
        const long warmup = world.decision_steps;
        const long total = warmup + static_cast<long>(options.windows) * world.decision_steps;
        while (swarm.step < total) {
          if (swarm.step == warmup) {
            swarm.decisions = 0;
            swarm.sum_events = swarm.sum_events2 = swarm.sum_density = 0.0;
          }
          step(world, swarm, rng);
        }
        windows += swarm.decisions;
        sum_e += swarm.sum_events;
        sum_e2 += swarm.sum_events2;
        sum_d += swarm.sum_density;
      }
      CalibrationRow row;
      row.resource = static_cast<int>(res);
      row.radius = r.radius;
      row.robots = k;
      row.windows = windows;
      if (windows > 0) {
        const auto w = static_cast<double>(windows);
        row.mean_events = sum_e / w;
        row.sd_events = std::sqrt(std::max(0.0, sum_e2 / w - row.mean_events * row.mean_events));
        row.mean_density = sum_d / w;
      }
      row.leave_q = scenario.controller.theta / (1.0 + scenario.controller.rho * row.mean_density * row.mean_density);
      row.robots_per_m2 = k / area;
      rows.push_back(row);
    }
  }
  return rows;
}

std::string calibration_to_csv(const std::vector<CalibrationRow>& rows) {
  std::string out = "resource,radius,robots,robots_per_m2,windows,mean_events,sd_events,mean_D,Q_at_mean_D\n";
  for (const CalibrationRow& r : rows)
    out += fmt::format("{},{},{},{:.2f},{},{:.3f},{:.3f},{:.4f},{:.5g}\n", r.resource, r.radius, r.robots,
                       r.robots_per_m2, r.windows, r.mean_events, r.sd_events, r.mean_density, r.leave_q);
  return out;
}

}  // namespace swarmtune::sim
