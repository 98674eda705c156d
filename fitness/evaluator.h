#pragma once
// The parallel batch evaluator: many (candidate, trial) simulations on a TBB pool. Each
// simulation's seed is derived from (master seed, purpose, round, variant, trial) — and the
// candidate's index only when common random numbers are off — so the results are byte-identical
// at any thread count.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fitness/fitness.h"
#include "fitness/protocol.h"
#include "sim/engine.h"
#include "sim/rng.h"

namespace swarmtune::fitness {

struct Candidate {
  double theta = 1.0;
  double rho = 600.0;
};

struct Evaluation {
  Candidate candidate;
  FitnessSummary overall;
  std::vector<FitnessSummary> per_variant;   // protocol order
  std::vector<TrialRecord> trials;           // variant-major, protocol order
  long simulations = 0;
  bool valid = true;                         // false if a simulation failed or was non-finite
  std::string error;
};

struct EvaluatorOptions {
  std::uint64_t seed = 1;
  int threads = 0;                           // 0 = all hardware threads
};

void validate(const EvaluatorOptions& options);   // threads in [0, 4096]

// The seed of one simulation: derive_seed(master, {purpose, round, variant, trial}), with the
// candidate's index appended when common random numbers are off. The evaluator uses exactly this,
// so anyone can replay one trial (e.g. to draw it) with the same engine.
std::uint64_t trial_seed(std::uint64_t master, sim::Stream purpose, std::uint64_t round,
                         std::size_t variant, int trial,
                         std::optional<std::size_t> candidate = std::nullopt);

class Evaluator {
 public:
  Evaluator(sim::Engine engine, Protocol protocol, EvaluatorOptions options);

  // Evaluate every candidate on round `round` of the protocol's trials. `purpose` separates the
  // GA's training trials (Stream::trial) from held-out re-evaluation (Stream::held_out).
  std::vector<Evaluation> evaluate(std::span<const Candidate> candidates, std::uint64_t round,
                                   sim::Stream purpose = sim::Stream::trial);
  Evaluation evaluate_one(const Candidate& candidate, std::uint64_t round,
                          sim::Stream purpose = sim::Stream::trial);

  const Protocol& protocol() const { return protocol_; }
  long simulations_run() const { return simulations_; }   // total so far

 private:
  sim::Engine engine_;
  Protocol protocol_;
  EvaluatorOptions options_;
  long simulations_ = 0;
};

}  // namespace swarmtune::fitness
