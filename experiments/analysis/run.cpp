#include "experiments/analysis/run.h"

#include "sim/rng.h"
#include "sim/world.h"

namespace swarmtune::analysis {

namespace {
void record(const sim::World& world, const sim::Swarm& swarm, sim::OccupancyTrace& trace) {
  const std::size_t cols = trace.columns();
  const std::size_t base = trace.counts.size();
  trace.counts.resize(base + cols, 0.0);
  for (std::size_t i = 0; i < swarm.x.size(); ++i)
    trace.counts[base + static_cast<std::size_t>(sim::resource_at(world, swarm.x[i], swarm.y[i], swarm.step) + 1)] +=
        1.0;
  trace.times.push_back(static_cast<double>(swarm.step) * world.dt);
}
}  // namespace

sim::OccupancyTrace simulate_until(const sim::Scenario& scenario, std::uint64_t seed, const StopRule& stop) {
  sim::validate(scenario);
  // The same streams as sim::simulate (sim/world.cpp).
  sim::Rng placement(sim::derive_seed(seed, {sim::stream_id(sim::Stream::placement)}));
  sim::Rng rng(sim::derive_seed(seed, {sim::stream_id(sim::Stream::robot)}));
  const sim::World world = sim::make_world(scenario, placement);
  sim::Swarm swarm = sim::make_swarm(world, placement, rng);

  sim::OccupancyTrace trace;
  trace.robots = scenario.robots;
  trace.resources = static_cast<int>(world.resources.size());
  trace.target = scenario.target_index();
  trace.duration = static_cast<double>(world.steps) * world.dt;
  for (const sim::PlacedResource& p : world.resources) trace.appears_at.push_back(p.appears_at);
  const std::size_t cols = trace.columns();
  const auto last_row = [&] { return std::span<const double>(trace.counts.data() + trace.counts.size() - cols, cols); };
  record(world, swarm, trace);
  if (stop && stop(last_row(), trace.times.back())) return trace;
  while (swarm.step < world.steps) {
    sim::step(world, swarm, rng);
    if (swarm.step % world.steps_per_sample == 0) {
      record(world, swarm, trace);
      if (stop && stop(last_row(), trace.times.back())) break;
    }
  }
  return trace;
}

}  // namespace swarmtune::analysis
