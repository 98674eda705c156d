#pragma once
// Collective choice on an occupancy trace (docs/simulator.md): an episode is a maximal run of samples in
// which one resource holds more than `quorum` × N robots; the trial's choice is its longest
// episode (ties: the earliest), s its start, d its duration.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/trace.h"

namespace swarmtune::fitness {

enum class EpisodeRule { longest, first, last };

struct ChoiceRule {
  double quorum = 0.5;  // fraction of N, strictly exceeded
  EpisodeRule episode = EpisodeRule::longest;
};

struct TrialRecord {
  int chosen = -1;                   // resource index, -1 = no choice
  double start = 0.0;                // s
  double duration = 0.0;             // s
  double run_duration = 0.0;         // s, the trial's T
  bool target = false;               // chosen == trace.target
  std::vector<double> final_counts;  // outside, r0, r1, ... at the last sample
  int episodes = 0;                  // quorum episodes seen, all resources together
};

TrialRecord detect_choice(const sim::OccupancyTrace& trace, const ChoiceRule& rule);

void validate(const ChoiceRule& rule);  // throws std::invalid_argument naming the field

// Figure 4D's decision time: the first sample time (s) at which `resource` holds more than
// quorum × N robots, once it exists; nullopt if never.
std::optional<double> first_time_above(const sim::OccupancyTrace& trace, int resource, double quorum = 0.5);
// Figure 5C's adaptation time: the first sample time (s), once both exist, at which resource `a`
// holds more robots than resource `b`; nullopt if never.
std::optional<double> first_time_more(const sim::OccupancyTrace& trace, int a, int b);

// "longest", "first", "last" (the protocol file's spelling); parse throws naming `field`.
std::string to_string(EpisodeRule rule);
EpisodeRule parse_episode_rule(std::string_view text, const std::string& field = "choice.episode");

}  // namespace swarmtune::fitness
