#pragma once
// The paper's procedure for the target's size: "The size of the target resource is identified
// using simulations in which resources of various sizes are presented to the robots. The target
// resource is the one constantly preferred by the group." Every pair of candidate radii is offered
// to the group (random placement, `trials` trials per pair); the trial's choice is its longest
// quorum episode (fitness/choice.h). The target is the radius whose worst pairing it still wins
// most often; it is "constantly preferred" when it wins more than half of the decided trials
// against every other radius.

#include <cstdint>
#include <functional>
#include <vector>

#include "fitness/choice.h"
#include "sim/scenario.h"

namespace swarmtune::fitness {

struct TargetSizeOptions {
  std::vector<double> radii;  // m, at least 2, distinct
  int trials = 20;            // per pair
  std::uint64_t seed = 1;
  int threads = 0;  // 0 = all hardware threads
  ChoiceRule choice;
};

struct TargetSizeResult {
  std::vector<double> radii;  // sorted ascending
  // wins[i][j]: trials in which radius i was chosen when offered with radius j;
  // decided[i][j]: trials of that pair with a choice (symmetric).
  std::vector<std::vector<int>> wins, decided;
  int trials = 0;
  std::vector<double> worst_share;  // per radius: min over j of wins[i][j] / trials
  std::vector<double> mean_share;   // per radius: mean over j of wins[i][j] / trials
  int preferred = -1;               // index of the largest worst_share (ties: larger mean_share)
  bool constant = false;            // preferred wins > half of decided trials against every j
  long simulations = 0;
};

void validate(const TargetSizeOptions& options, const sim::Scenario& base);

// `base` gives the group, arena, duration and controller; its resources are replaced by each
// pair. `tick` (optional) is called once per finished simulation, from any thread.
TargetSizeResult find_target_size(const sim::Scenario& base, const TargetSizeOptions& options,
                                  const std::function<void()>& tick = {});

}  // namespace swarmtune::fitness
