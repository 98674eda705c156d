#pragma once
// How many robots a resource can host, measured rather than assumed (docs/simulator.md: capacity must
// emerge from bodies, sensing and the controller, never be a hard cap). For each radius the
// resource stands alone at the arena's centre and nobody decides to leave (θ = 0):
//   filled — the group starts off the resource, in Explore, and joins it for the scenario's
//            duration; what it holds at the end is what arrivals can still add to a crowd
//            (equation 2's saturation factor 1 − X/S is about joining);
//   kept   — the group (as many as can be placed) starts on it, in Stay; what is left at the end
//            is what the resource keeps once it has them.
// Equation 2's S for the same radius (S = N for the target, ∝ area) is printed beside it.

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/scenario.h"

namespace swarmtune::sim {

struct CapacityOptions {
  std::vector<double> radii;  // m; empty = the scenario's resources' radii
  int runs = 10;              // independent runs per radius and start
  std::uint64_t seed = 1;
};

struct CapacityRow {
  double radius = 0.0;  // m
  int robots = 0;       // the group, N
  int runs = 0;
  double filled = 0.0;  // mean robots on it at the end, group released outside
  double filled_sd = 0.0;
  int filled_min = 0, filled_max = 0;
  int placed = 0;             // robots released on it for `kept` (N, or fewer if N do not fit)
  double kept = 0.0;          // mean robots still on it at the end, group released on it
  double mean_events = 0.0;   // collision events per 30 s window while filled (second half of the run)
  double mean_density = 0.0;  // D of those windows, in the scenario's density convention
  double model_s = 0.0;       // equation 2's S: N · (r / r_target)², r_target the scenario's target
};

std::vector<CapacityRow> measure_capacity(const Scenario& scenario, const CapacityOptions& options);

// The scenario with one resource of `radius` at the arena's centre (the target) and θ = 0, as
// measure_capacity runs it; throws std::invalid_argument naming the radius if that is invalid.
Scenario lone_resource(const Scenario& scenario, double radius);
// One `filled` run of measure_capacity on a lone_resource() scenario: the group released off the
// resource; how many are on it at the end, and the collision events and decision windows
// counted in the second half of the run.
struct FillRun {
  int on = 0;
  long windows = 0;
  double events = 0.0;
  double density = 0.0;  // D summed over those windows
};
FillRun fill_run(const Scenario& alone, std::uint64_t seed);
std::string capacity_to_csv(const std::vector<CapacityRow>& rows);

// The radius → `filled` curve of a capacity table (capacity_to_csv's format; other columns are
// ignored), for equation 2's S taken from the simulator. Throws naming `source`, the line and the
// field when the table is malformed, has fewer than one row, or repeats a radius.
std::vector<std::pair<double, double>> parse_capacity_csv(std::string_view text, const std::string& source);
// S at `radius`, interpolated linearly between measured radii; throws naming the radius and the
// measured range when it lies outside it (no extrapolation).
double capacity_at(const std::vector<std::pair<double, double>>& curve, double radius, const std::string& source);

}  // namespace swarmtune::sim
