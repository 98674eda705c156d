#pragma once
// The trials of one point of Figures 4C, 4D and 5C as data: what each trial simulates, from which
// seed, and the one number it reports. Described this way, a point's trials are jobs the MPI
// backend can hand out (fitness/cluster.h): rank 0 sends the description as text, every rank
// rebuilds the same trials from it, and each result comes back to its trial's slot, so the
// figure's files are the bytes of one process at any rank and thread count.

#include <cstdint>
#include <map>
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
struct Context;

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

// What a figure runs for a point: run_point, or under --shard its shard's trials alone (into
// context.trials; the others are NaN), or under --merge-trials the point's trials from
// context.trials (std::invalid_argument naming the point when any is missing there).
std::vector<double> point_numbers(const Context& context, const PointTrials& point, Progress& progress);

// `experiment --shard I/N` and `--merge-trials`: the points' trials split over N independent
// processes (a Slurm job array, no MPI), then joined. Shard I runs trial i of every point where
// i mod N = I and keeps its numbers here; the merge reads every shard's back and the figure takes
// each point's trials from them instead of running them, so its files are one process's.
// A point is known by its point_trials_text, so trials made with other settings, readings or
// seeds never stand in for a point's own.
class TrialStore {
 public:
  // That `point` has `trials` trials (a shard may run none of them); throws for another count.
  void add_point(const std::string& point, std::size_t trials);
  // Trial `trial`'s number of `point` (added first); throws std::invalid_argument naming `source`
  // when the store holds another number for it.
  void add(const std::string& point, std::size_t trial, double value, const std::string& source);
  // All `trials` numbers of `point` in trial order, or an empty vector with *found set to how
  // many the store holds.
  std::vector<double> find(const std::string& point, std::size_t trials, std::size_t* found) const;
  // One JSON line per point: {"point": text, "shard": "I/N", "trials": n, "values": [cell...]},
  // values for trials I, I + N, ... in order (cell() form: inf for a run that never reached its event).
  std::string shard_text(int index, int count) const;
  // A shard file's lines into the store; throws std::invalid_argument naming `source`, the line
  // and the field for a damaged one.
  void read_shard(std::string_view text, const std::string& source);
  std::size_t points() const { return points_.size(); }

 private:
  struct Point {
    std::size_t trials = 0;
    std::map<std::size_t, double> values;  // by trial
  };
  std::map<std::string, Point, std::less<>> points_;
};

// How many of `trials` trials shard I of N runs (trials I, I + N, ...).
std::size_t shard_trials(std::size_t trials, std::size_t index, std::size_t count);

// The text a worker rebuilds a point from (JSON: the scenario as TOML, numbers exact), and back;
// parse_point_trials throws std::invalid_argument naming `source` and what is wrong.
std::string point_trials_text(const PointTrials& point);
PointTrials parse_point_trials(std::string_view text, const std::string& source);

// The jobs a worker makes from the text rank 0 sent in a batch of kind fitness::kPointJobs (one
// job per trial).
std::unique_ptr<fitness::Jobs> point_trial_jobs(const std::string& text);

}  // namespace swarmtune::paper
