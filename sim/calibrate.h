#pragma once
// How the density estimate D responds to density: k = 1..N robots confined to one resource
// (θ = 0, so nobody leaves by choice), the collision events and D of every 30 s window.

#include <cstdint>
#include <string>
#include <vector>

#include "sim/scenario.h"

namespace swarmtune::sim {

struct CalibrationRow {
  int resource = 0;          // index in the scenario
  double radius = 0.0;       // m
  int robots = 0;            // k
  long windows = 0;          // decision windows measured
  double mean_events = 0.0;  // collision events per window
  double sd_events = 0.0;
  double mean_density = 0.0;   // D per window
  double leave_q = 0.0;        // θ/(1+ρ·D̄²) with the scenario's θ, ρ at the mean D
  double robots_per_m2 = 0.0;  // k / resource area
};

struct CalibrationOptions {
  int windows = 20;  // decision windows per run (after a one-window warm-up)
  int runs = 3;      // independent runs per (resource, k)
  std::uint64_t seed = 1;
};

std::vector<CalibrationRow> calibrate(const Scenario& scenario, const CalibrationOptions& options);
std::string calibration_to_csv(const std::vector<CalibrationRow>& rows);

}  // namespace swarmtune::sim
