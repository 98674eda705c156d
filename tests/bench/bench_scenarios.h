#pragma once
// The simulator's three benchmark set-ups, shared by sim_bench (CPU time) and sim_instructions
// (callgrind instruction counts), so both measure the same runs.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "sim/engine.h"
#include "sim/rng.h"
#include "sim/readings.h"
#include "sim/scenario.h"

namespace swarmtune::bench {

using swarmtune::sim::Scenario;

inline Scenario fig4a() { return swarmtune::sim::figure4a_scenario(); }

// The same on the calibrated readings, every command's default (proximity collisions counted in
// a pass of their own, the trigger at about 3.4 cm).
inline Scenario fig4a_calibrated() {
  Scenario s = fig4a();
  swarmtune::sim::apply_readings(s, "calibrated");
  return s;
}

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

// The same on the calibrated readings (the cell path's proximity count included), 1 h: the
// figures' large groups (Figures 4C, 4D and 5C at N >= 50) run on these.
inline Scenario table1_100_calibrated() {
  Scenario s = table1_100();
  swarmtune::sim::apply_readings(s, "calibrated");
  s.duration = 3600.0;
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

// 64 leave rules as a GA generation holds them, for simulate_shared: `spread` draws them like a
// first generation (θ uniform in [0, 1], log10 ρ uniform in [0, 9]); otherwise like a population
// gathered on the fitness plateau (θ ~ N(0.3, 0.15), log10 ρ ~ N(7, 1.5), clipped to the same box;
// synthetic, near the reproduction's populations at 100+ generations: results/history/README.md §0b).
inline std::vector<swarmtune::sim::LeaveRule> generation_rules(bool spread, std::size_t count = 64) {
  swarmtune::sim::Rng rng(spread ? 11 : 12);
  std::vector<swarmtune::sim::LeaveRule> rules(count);
  for (auto& r : rules) {
    const double theta = spread ? rng.uniform() : 0.3 + 0.15 * rng.normal();
    const double gene = spread ? 9.0 * rng.uniform() : 7.0 + 1.5 * rng.normal();
    r.theta = std::clamp(theta, 0.0, 1.0);
    r.rho = std::pow(10.0, std::clamp(gene, 0.0, 9.0));
  }
  return rules;
}

}  // namespace swarmtune::bench
