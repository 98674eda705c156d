#pragma once
// The controller's motions (paper, Materials and Methods): a straight run of random length, a
// random-walk turn, an avoidance turn, the U-turn of BackToResource, and entering Stay. Internal
// to the simulator: world.cpp starts every robot's first run with them, step.cpp, which defines
// them (in the step loop's translation unit, where the compiler can inline them), the rest.

#include <cstddef>
#include <numbers>

#include "sim/world.h"

namespace swarmtune::sim::detail {

inline constexpr double kPi = std::numbers::pi;

// A straight run of exponentially distributed length (the heading renormalised).
void start_run(const World& world, Swarm& w, std::size_t i, Rng& rng);
// A turn by `angle` (signed, counter-clockwise positive) spread evenly over `steps` steps.
void start_rotation(Swarm& w, std::size_t i, Motion motion, double angle, int steps);
// The random walk's turn on the spot: angle uniform in (−π, π] at the cruise spin rate.
void start_turn(const World& world, Swarm& w, std::size_t i, Rng& rng);
// BackToResource's U-turn, either way with equal chance.
void start_u_turn(const World& world, Swarm& w, std::size_t i, Rng& rng);
// Stay on `resource` with a fresh 30 s window and no events counted.
void enter_stay(const World& world, Swarm& w, std::size_t i, int resource);

}  // namespace swarmtune::sim::detail
