// Support for the tests and benchmarks that stand in for the robot simulator: an occupancy trace
// of a scenario's run with its header filled in (group size, resources, target, duration, when
// each resource appears) and no samples yet, for a fake engine to append to.

#pragma once

#include "sim/scenario.h"
#include "sim/trace.h"

namespace swarmtune::test {

inline sim::OccupancyTrace trace_header(const sim::Scenario& s) {
  sim::OccupancyTrace trace;
  trace.robots = s.robots;
  trace.resources = static_cast<int>(s.resources.size());
  trace.target = s.target_index();
  trace.duration = s.duration;
  for (const sim::Resource& r : s.resources) trace.appears_at.push_back(r.appears_at);
  return trace;
}

}  // namespace swarmtune::test
