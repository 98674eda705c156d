#pragma once
// An engine turns (scenario, seed) into an occupancy trace. The robot simulator and the
// mean-field models are engines; fitness, GA and figures only ever see traces.

#include <cstdint>
#include <functional>

#include "sim/scenario.h"
#include "sim/trace.h"

namespace swarmtune::sim {

// Must be callable concurrently from many threads (no shared mutable state).
using Engine = std::function<OccupancyTrace(const Scenario& scenario, std::uint64_t seed)>;

// The fixed-timestep e-puck simulator (sim/world.h).
Engine robot_engine();

}  // namespace swarmtune::sim
