#pragma once
// Seconds → control steps, checked. Every time in a scenario becomes a step count, and the
// controller keeps its countdowns (decision window, avoidance, BackToResource, runs) in 32-bit
// counters that it decrements below zero; a count above kMaxSteps could wrap them, and
// std::lround of a value past LONG_MAX is unspecified. So one function converts, and throws for
// what does not fit instead of letting a cast produce a silently wrong count.

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

namespace swarmtune::sim {

// 2^30 steps: half of INT32_MAX, so a 32-bit countdown has room to go below zero. At the
// default 0.1 s step that is about 3.4 years of simulated time.
inline constexpr long kMaxSteps = 1L << 30;

// round(seconds / dt) for a finite seconds ≥ 0 and dt > 0, when it is at most `max_steps`;
// otherwise std::invalid_argument naming `field`, the value and the largest allowed value,
// e.g. "controller.decision_period = 2e+08: must be a finite number of seconds in
// [0, 1.073741824e+08] (at most 1073741824 control steps of 0.1 s)".
inline long checked_steps(std::string_view field, double seconds, double dt, long max_steps = kMaxSteps) {
  if (!(std::isfinite(dt) && dt > 0.0))
    throw std::invalid_argument(fmt::format("control_step = {}: must be a finite number > 0", dt));
  const double largest = static_cast<double>(max_steps) * dt;
  const double steps = seconds / dt;
  if (!std::isfinite(seconds) || seconds < 0.0 || !(steps < static_cast<double>(max_steps) + 0.5))
    throw std::invalid_argument(
        fmt::format("{} = {}: must be a finite number of seconds in [0, {}] (at most {} control steps of {} s)", field,
                    seconds, largest, max_steps, dt));
  return std::lround(steps);
}

}  // namespace swarmtune::sim
