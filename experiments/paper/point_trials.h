#pragma once
// The trials of one point of Figures 4C, 4D and 5C as data: what each trial simulates, from which
// seed, and the one number it reports. Described this way, a point's trials are jobs the MPI
// backend can hand out (fitness/cluster.h): rank 0 sends the description as text, every rank
// rebuilds the same trials from it, and each result comes back to its trial's slot, so the
// figure's files are the bytes of one process at any rank and thread count.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fitness/cluster.h"
#include "fitness/evaluator.h"
#include "sim/rng.h"
#include "sim/scenario.h"

namespace swarmtune::paper {

class Progress;

// What a trial reports.
enum class Outcome {
  chosen,           // the resource holding most robots at the end (chosen_at_end; -1 = a tie)
  decision_time,    // first sample time at which the target holds more than half the robots
  adaptation_time,  // time from `appears` to the first sample after it at which the target
                    // holds more robots than `other`
};

struct PointTrials {
  sim::Scenario scenario;  // validated by the caller; run as it is
  std::uint64_t seed = 0;  // trial i runs from sim::derive_seed(seed, {i})
  int trials = 0;
  Outcome outcome = Outcome::chosen;
  int target = 0, other = 0;  // resource indices (the times' outcomes)
  double appears = 0.0;       // s, adaptation_time only
};

// Trial i's number: the chosen resource's index (-1 for a tie), or the time in s (+inf when the
// run reaches its cap first). Runs stop at the event, as analysis::simulate_until does.
double run_trial(const PointTrials& point, std::size_t i);

// Every trial's number, in trial order: over the MPI ranks when `distributor` is given, else on
// `threads` TBB threads (0 = all) here. Ticks `progress` per trial run here and finishes it.
std::vector<double> run_point(const PointTrials& point, int threads, fitness::Distributor* distributor,
                              Progress& progress);

// The text a worker rebuilds a point from (JSON: the scenario as TOML, numbers exact), and back;
// parse_point_trials throws std::invalid_argument naming `source` and what is wrong.
std::string point_trials_text(const PointTrials& point);
PointTrials parse_point_trials(std::string_view text, const std::string& source);

// The name a distributor's batch of point trials carries (fitness::Distributor::Batch::engine),
// and the jobs a worker makes from the text rank 0 sent (one job per trial).
inline constexpr const char* kPointTrialJobs = fitness::kPointJobs;
std::unique_ptr<fitness::Jobs> point_trial_jobs(const std::string& text);

}  // namespace swarmtune::paper
