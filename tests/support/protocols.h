#pragma once
// A small two-variant protocol for the evaluator tests (6 robots, 600 s, sampled every 5 s): the
// target of 0.25 m beside a larger (0.3 m) and a smaller (0.2 m) resource.

#include <string>

#include "fitness/protocol.h"

namespace swarmtune::test {

inline fitness::Protocol small_protocol(bool common_random_numbers, int larger_trials, int smaller_trials) {
  fitness::Protocol p = fitness::parse_protocol(R"(
name = "small"
[scenario]
robots = 6
duration = 600.0
sample_period = 5.0
[[variants]]
name = "larger"
trials = )" + std::to_string(larger_trials) + R"(
[[variants.resources]]
radius = 0.25
target = true
[[variants.resources]]
radius = 0.3
[[variants]]
name = "smaller"
trials = )" + std::to_string(smaller_trials) + R"(
[[variants.resources]]
radius = 0.25
target = true
[[variants.resources]]
radius = 0.2
)",
                                                "small protocol");
  p.common_random_numbers = common_random_numbers;
  return p;
}

}  // namespace swarmtune::test
