#pragma once
// The simulator's three benchmark set-ups, shared by sim_bench (CPU time) and sim_instructions
// (callgrind instruction counts), so both measure the same runs.

#include <cmath>

#include "sim/scenario.h"

namespace swarmtune::bench {

using swarmtune::sim::Scenario;

inline Scenario fig4a() { return swarmtune::sim::figure4a_scenario(); }

// Table 1, 100 robots: target 0.578 m, arena 2.312 m, 8323.1 s; second resource 1.8× the target.
inline Scenario table1_100() {
  Scenario s = fig4a();
  s.robots = 100;
  s.arena_radius = 2.312;
  s.duration = 8323.1;
  s.resources[0].radius = 0.578;
  s.resources[1].radius = 1.8 * 0.578;
  return s;
}

// 1000 robots: Table 1's 100-robot set-up with every length scaled by √10 (same density), 1 h.
inline Scenario swarm_1000() {
  Scenario s = table1_100();
  const double k = std::sqrt(10.0);
  s.robots = 1000;
  s.arena_radius *= k;
  s.resources[0].radius *= k;
  s.resources[1].radius *= k;
  s.duration = 3600.0;
  return s;
}

}  // namespace swarmtune::bench
