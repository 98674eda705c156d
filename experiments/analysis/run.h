#pragma once
// One robot simulation that may stop early. It draws exactly what sim::simulate draws (the same
// placement and behaviour streams of `seed`, the same steps, the same samples: a robot is on a
// resource when its centre is), so its trace is a prefix of simulate()'s; `stop` is asked after
// every sample and ends the run at the first one it accepts. Figure 5C's runs last up to 4× Table
// 1's duration but most adapt long before: stopping there is exact and cuts the cost.

#include <cstdint>
#include <functional>
#include <span>

#include "sim/scenario.h"
#include "sim/trace.h"

namespace swarmtune::analysis {

// `row` is the sample just recorded (outside, r0, r1, ...), `t` its time in s.
using StopRule = std::function<bool(std::span<const double> row, double t)>;

// The trace up to and including the first sample where stop() is true (or the whole run).
// trace.duration stays the scenario's duration (the cap), so a caller tells a stopped run from a
// finished one by its last sample time.
sim::OccupancyTrace simulate_until(const sim::Scenario& scenario, std::uint64_t seed, const StopRule& stop);

}  // namespace swarmtune::analysis
