#pragma once
// Putting one robot of a Swarm where a test wants it.

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "sim/world.h"

namespace swarmtune::sim::test {

// A robot moved by hand breaks the bound the step's skips rest on (no robot moves more than
// max_move in a step): forget every skip, so that the next step looks again.
inline void forget_skips(Swarm& w) {
  for (RobotState& r : w.robot) r.quiet = r.ground_quiet = 0;
  std::fill(w.count_quiet.begin(), w.count_quiet.end(), 0);
  std::fill(w.list_built.begin(), w.list_built.end(), Swarm::kNeverBuilt);
}

// Robot i at (x, y), heading `heading` radians, on a straight run long enough to outlast the test.
inline void hold_straight(Swarm& w, std::size_t i, double x, double y, double heading) {
  forget_skips(w);
  w.x[i] = x;
  w.y[i] = y;
  w.robot[i].c = std::cos(heading);
  w.robot[i].s = std::sin(heading);
  w.robot[i].motion = Motion::forward;
  w.robot[i].motion_left = 100000;
  w.robot[i].rc = 1.0;
  w.robot[i].rs = 0.0;
}

}  // namespace swarmtune::sim::test
