#pragma once
// Putting one robot of a Swarm where a test wants it.

#include <cmath>
#include <cstddef>

#include "sim/world.h"

namespace swarmtune::sim::test {

// Robot i at (x, y), heading `heading` radians, on a straight run long enough to outlast the test.
inline void hold_straight(Swarm& w, std::size_t i, double x, double y, double heading) {
  w.x[i] = x;
  w.y[i] = y;
  w.c[i] = std::cos(heading);
  w.s[i] = std::sin(heading);
  w.motion[i] = Motion::forward;
  w.motion_left[i] = 100000;
  w.rc[i] = 1.0;
  w.rs[i] = 0.0;
}

}  // namespace swarmtune::sim::test
