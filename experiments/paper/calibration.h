#pragma once
// The calibration of the simulator's readings to the paper's published behaviour
// (docs/calibration.md): one loss over ten targets — capacity, Figure 4A/B, the Figure 4C inset,
// Figure 5A/B — that never looks at the GA's answer, the fitness or the number 600. `swarmtune
// fit-sim` searches it with the project's GA (ga/run.h), whose objective this provides.
//
// A candidate is a controller (θ, ρ) and the readings of an N-dimensional space (its `extra`
// settings). For each candidate: the capacity runs first, which also measure c_ref (D = 1 on
// the crowded target, the paper's definition); then the figures' runs with that c_ref.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "sim/rng.h"
#include "sim/scenario.h"

namespace swarmtune::paper {

// How many runs each target gets.
struct CalibrationCounts {
  int capacity_runs = 10;  // per capacity radius
  int fig4b_trials = 35;
  int inset_trials = 50;  // per inset ratio
  int fig5b_trials = 35;
};

// The scenarios the targets run on (the shipped files: docs/calibration.md names them).
struct CalibrationSetup {
  sim::Scenario capacity10;   // Table 1's set-up for 10 robots; its target radius is 0.25 m
  sim::Scenario capacity20;   // Table 1's set-up for 20 robots; its target radius is 0.334 m
  double small_radius = 0.2;  // m, the GA protocol's smaller resource
  sim::Scenario fig4a;        // target 0.25 m and the 0.45 m resource
  sim::Scenario inset;        // Figure 4C's 10-robot set-up: the other resource is resized
  sim::Scenario fig5;         // the 0.45 m resource, the target appearing at 300 s
  std::vector<double> discriminated_ratios = {0.73, 1.73};
  std::vector<double> random_ratios = {0.9, 1.1, 1.3};
};

// Throws std::invalid_argument naming the field when a count is not in [1, 100000] or a scenario
// lacks the target / the other resource a target needs.
void validate(const CalibrationSetup& setup, const CalibrationCounts& counts);

// One target's result: what was measured and how far outside its tolerance it lies, in the
// target's unit (0 inside).
struct TargetTerm {
  std::string name;
  double measure = 0.0;
  double error = 0.0;
  std::string met_when;  // the tolerance, for people ("≥ 9.5 robots")
};

struct CalibrationPoint {
  double c_ref = 0.0;  // measured on the crowded 0.25 m target (events per window)
  std::vector<TargetTerm> terms;
  double loss = 0.0;  // Σ error²
  long simulations = 0;
  bool valid = true;
  std::string error;  // why not, when invalid
};

// The ten terms from the raw measures (exposed for tests): capacity means, shares of trials
// choosing the target, and the Figure 5B median adaptation time (s; +∞ = never).
struct CalibrationMeasures {
  double capacity_target = 0.0, capacity_small = 0.0, capacity_20 = 0.0;
  double fig4b_share = 0.0;
  std::vector<double> discriminated_shares, random_shares;  // CalibrationSetup's ratio order
  double fig5b_median = 0.0;
  double fig5b_never = 3300.0;  // s counted for a trial that never adapts
};
CalibrationPoint score_measures(const CalibrationSetup& setup, const CalibrationMeasures& measures);

// Every candidate's point on `round` of stream `purpose` (training: Stream::trial with the
// generation; confirmation: Stream::held_out). Seeds: derive_seed(seed, {purpose, round, target
// tag, trial}), common to all candidates (common random numbers); results never depend on
// `threads`. A candidate whose settings make an invalid scenario is an invalid point.
std::vector<CalibrationPoint> score_candidates(const CalibrationSetup& setup, const CalibrationCounts& counts,
                                               std::span<const fitness::Candidate> candidates, std::uint64_t seed,
                                               sim::Stream purpose, std::uint64_t round, int threads);

// The GA's view of a point: fitness = −loss (higher is better), one "trial" per simulation.
fitness::Evaluation to_evaluation(const fitness::Candidate& candidate, const CalibrationPoint& point);

// A point as one line of points.jsonl: the candidate, c_ref, every term and the loss.
nlohmann::json point_json(const fitness::Candidate& candidate, const CalibrationPoint& point);

// A protocol recording every scenario the calibration runs and its count (for the run's
// config.toml and the resume check): variants named after the targets.
fitness::Protocol calibration_protocol(const CalibrationSetup& setup, const CalibrationCounts& counts);

// ρ of the crowded convention (D = events / c_ref) in the other conventions: per e_max
// (ρ · (e_max / c_ref)²), and the other leave unit with the same leave probability at D = 1.
double rho_events_max(double rho, double c_ref, double e_max);
double rho_other_unit(double rho, sim::LeaveUnit unit, double window_seconds);

}  // namespace swarmtune::paper
