#pragma once
// The occupancy trace: the seam between the engines (robot simulator, mean-field model) and
// everything that scores them. Robots outside any resource and on each resource, sampled at a
// fixed period. Counts are doubles so the ODE can emit expected (fractional) counts; the robot
// simulator and the stochastic model emit whole numbers.

#include <cstddef>
#include <string>
#include <vector>

namespace swarmtune::sim {

struct OccupancyTrace {
  int robots = 0;                  // group size N
  int resources = 0;               // number of resources k
  int target = -1;                 // index of the target resource, -1 if none
  double duration = 0.0;           // s, the run's length T
  std::vector<double> appears_at;  // s, per resource: before this the resource does not exist
  std::vector<double> times;       // s, one per sample
  std::vector<double> counts;      // row-major: times.size() rows × (1 + resources) columns,
                                   // column 0 = outside, column 1 + i = on resource i

  std::size_t samples() const { return times.size(); }
  std::size_t columns() const { return static_cast<std::size_t>(resources) + 1; }
  double outside(std::size_t row) const { return counts[row * columns()]; }
  double on(std::size_t row, int resource) const {
    return counts[row * columns() + 1 + static_cast<std::size_t>(resource)];
  }
};

// CSV with header t,outside,r0,r1,...; integers printed without decimals.
std::string trace_to_csv(const OccupancyTrace& trace);

}  // namespace swarmtune::sim
