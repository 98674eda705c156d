#pragma once
// The parallel batch evaluator: many (candidate, trial) simulations on a TBB pool. Each
// simulation's seed is derived from (master seed, purpose, round, variant, trial) — and the
// candidate's index only when common random numbers are off — so the results are byte-identical
// at any thread count.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "fitness/fitness.h"
#include "fitness/protocol.h"
#include "sim/engine.h"
#include "sim/rng.h"

namespace swarmtune::fitness {

// A scenario key (sim::setting_keys()) or a program's parameter, and the value a candidate gives
// it; `text` is what a program is passed for it (a categorical's choice; empty: the number).
struct Setting {
  std::string key;
  double value = 0.0;
  std::string text{};
  friend bool operator==(const Setting&, const Setting&) = default;
};

struct Candidate {
  double theta = 1.0;
  double rho = 600.0;
  // The other parameters of an N-dimensional space (ga/space.h), in the space's order, applied
  // to every variant's scenario after θ and ρ. Empty for the paper's (θ, ρ). For a program's
  // space, every parameter of it (θ and ρ above unused).
  std::vector<Setting> extra{};
};

struct Evaluation {
  Candidate candidate;
  FitnessSummary overall;
  std::vector<FitnessSummary> per_variant;  // protocol order
  std::vector<TrialRecord> trials;          // variant-major, protocol order
  long simulations = 0;
  bool valid = true;  // false if a simulation failed or was non-finite
  std::string error;
};

class Distributor;

struct EvaluatorOptions {
  std::uint64_t seed = 1;
  int threads = 0;  // 0 = all hardware threads (per rank under MPI)
  // Set both to spread batches over an MPI job (fitness/cluster.h): the other ranks rebuild the
  // engine by this name, so it must name the engine the evaluator is given.
  std::string engine = "robot";
  Distributor* distributor = nullptr;  // nullptr: every simulation in this process
  // Asked between units of work (a simulation, or one trial's shared run) in this process; once it
  // answers true the rest of the batch is skipped and evaluate() throws Stopped. Empty: never.
  // A distributor's batch asks it too, on rank 0, and cancels the chunks the other ranks hold.
  std::function<bool()> stop_requested{};
};

// What evaluate() throws when options.stop_requested answered true during a batch: its results
// are incomplete and none is returned.
struct Stopped : std::runtime_error {
  Stopped() : std::runtime_error("the evaluation was stopped before it finished") {}
};

void validate(const EvaluatorOptions& options);  // threads in [0, 4096]

// The seed of one simulation: derive_seed(master, {purpose, round, variant, trial}), with the
// candidate's index appended when common random numbers are off. The evaluator uses exactly this,
// so anyone can replay one trial (e.g. to draw it) with the same engine.
std::uint64_t trial_seed(std::uint64_t master, sim::Stream purpose, std::uint64_t round, std::size_t variant, int trial,
                         std::optional<std::size_t> candidate = std::nullopt);

// One simulation's outcome: the trial's record, or why it failed (then the record is empty but
// for run_duration). What an MPI rank sends back, slot by slot.
struct JobResult {
  TrialRecord record;
  double value = 0.0;  // a program's fitness (ga/command_objective.h); 0 for a simulation
  std::string error;   // empty = fine
};

// Jobs that any process holding the same inputs runs identically, each into its own result slot:
// a BatchPlan's simulations on an engine (EngineJobs), or the runs of a program
// (ga/command_objective.h). What the MPI backend hands out in chunks.
class Jobs {
 public:
  virtual ~Jobs() = default;
  virtual std::size_t jobs() const = 0;
  // The jobs of one trial, side by side: a chunk for an MPI rank is a whole number of them.
  virtual std::size_t jobs_per_trial() const { return 1; }
  // Jobs [first, first + out.size()) on `threads` TBB threads (0 = all), result k into out[k].
  // `stop` (may be empty) is asked before each unit of work; once true, the rest are skipped and
  // their results say so.
  virtual void run_range(std::size_t first, std::span<JobResult> out, int threads,
                         const std::function<bool()>& stop) const = 0;
};

// A batch laid out as jobs, trial-major: candidate c's trial k (k = first[v] + t for trial t of
// variant v, variant-major within a candidate) is job k · candidates + c, so the candidates of
// one trial are neighbours and any range of jobs that spans a trial (an MPI chunk, say) holds all
// of its candidates, which share one run. Everything a job needs — its scenario and seed — follows
// from the protocol, the candidates and (seed, round, purpose), so any process holding those runs
// job j identically.
class BatchPlan {
 public:
  BatchPlan(const Protocol& protocol, std::span<const Candidate> candidates, std::uint64_t seed, std::uint64_t round,
            sim::Stream purpose);

  std::size_t jobs() const { return seeds_.size(); }
  std::size_t candidates() const { return candidates_; }
  std::size_t per_candidate() const { return variant_of_.size(); }
  // The job of candidate c's trial k (k in [0, per_candidate())).
  std::size_t job(std::size_t candidate, std::size_t trial) const { return trial * candidates_ + candidate; }
  // Runs job j on `engine`; never throws (a failure is the result's error).
  JobResult run(const sim::Engine& engine, std::size_t j) const;
  // Jobs [first, first + out.size()) on `threads` TBB threads (0 = all), result k into out[k].
  // With an engine that has a shared form and common random numbers on, the range's jobs of one
  // trial (every candidate without further settings) run as one call of it, which gives the same
  // bytes as running them one by one.
  // `stop` (may be empty): asked before each unit; once true, the remaining units are skipped
  // and their results say so.
  void run_range(const sim::Engine& engine, std::size_t first, std::span<JobResult> out, int threads,
                 const std::function<bool()>& stop = {}) const;
  // The evaluations, reduced in a fixed order from every job's result (results.size() == jobs()).
  std::vector<Evaluation> reduce(std::span<const Candidate> candidates, std::vector<JobResult> results) const;

 private:
  const Protocol* protocol_;
  std::size_t candidates_ = 0;
  std::vector<std::size_t> first_;        // first[v], and first[n_variants] = per_candidate
  std::vector<std::size_t> variant_of_;   // per trial index within a candidate
  std::vector<sim::Scenario> scenarios_;  // per (candidate, variant)
  std::vector<std::uint64_t> seeds_;      // per job
  // Per (candidate, variant): why the candidate's settings make the scenario invalid ("" = fine);
  // such a job is not simulated and the evaluation is invalid, naming the reason.
  std::vector<std::string> scenario_errors_;
  std::vector<bool> shares_;  // per candidate: no further settings, so it may share

  // Job j's candidate, its trial within the candidate, and its (candidate, variant) index into
  // scenarios_ and scenario_errors_.
  std::size_t candidate_of(std::size_t j) const { return j % candidates_; }
  std::size_t trial_of(std::size_t j) const { return j / candidates_; }
  std::size_t slot(std::size_t j) const { return candidate_of(j) * (first_.size() - 1) + variant_of_[trial_of(j)]; }

  // Jobs [first, first + count) grouped into units of work, each a single job or one trial's jobs.
  std::vector<std::vector<std::size_t>> units(const sim::Engine& engine, std::size_t first, std::size_t count) const;
  void run_unit(const sim::Engine& engine, std::span<const std::size_t> unit, std::size_t first,
                std::span<JobResult> out) const;
  // Job j's result from `given` (already simulated) or else from running `engine`.
  JobResult result_of(std::size_t j, const sim::Engine* engine, const sim::OccupancyTrace* given) const;
};

// A BatchPlan's jobs on an engine (both must outlive it); a trial is the plan's candidates.
class EngineJobs final : public Jobs {
 public:
  EngineJobs(const BatchPlan& plan, const sim::Engine& engine) : plan_(plan), engine_(engine) {}
  std::size_t jobs() const override { return plan_.jobs(); }
  std::size_t jobs_per_trial() const override { return std::max<std::size_t>(1, plan_.candidates()); }
  void run_range(std::size_t first, std::span<JobResult> out, int threads,
                 const std::function<bool()>& stop) const override {
    plan_.run_range(engine_, first, out, threads, stop);
  }

 private:
  const BatchPlan& plan_;
  const sim::Engine& engine_;
};

// Units [0, units) of work on `threads` TBB threads (0 = all), handed out one at a time (a unit
// costs milliseconds or more, so that is free and balances best). `stop` (may be empty) is asked
// before each: once true, skip(u) is called instead of run(u). Each unit must write only its own
// result slots, so that nothing depends on the order or the thread count. What every Jobs' run_range
// is made of.
void run_units(std::size_t units, int threads, const std::function<bool()>& stop,
               const std::function<void(std::size_t)>& run, const std::function<void(std::size_t)>& skip);

// Where a batch runs when it leaves this process: rank 0's side of the MPI backend
// (fitness/cluster.h). run() hands the jobs out over the ranks, this one included, and returns
// every result at its index; it throws (naming the rank) when a rank fails. The other ranks make
// the same jobs from the batch: a simulator engine's BatchPlan from the protocol, or, for the
// engine "program", a program's runs from its [objective] table (Cluster::serve).
class Distributor {
 public:
  virtual ~Distributor() = default;
  struct Batch {
    const std::string& engine;         // engine name, for the other ranks ("program": a program's runs)
    const std::string& protocol_toml;  // protocol_to_toml of the plan's protocol, or a program's [objective]
    std::span<const Candidate> candidates;
    std::uint64_t seed, round;
    sim::Stream purpose;
    int threads;  // per rank, 0 = all
    // Asked on rank 0 while the batch runs (may be empty): once true, run() stops handing out
    // jobs, cancels the chunks in flight, waits for every rank to answer and throws Stopped.
    const std::function<bool()>& stop_requested;
  };
  virtual std::vector<JobResult> run(const Batch& batch, const Jobs& jobs) = 0;
  // The jobs handed to other ranks so far, over every batch (for progress lines).
  virtual std::uint64_t jobs_remote() = 0;
};

class Evaluator {
 public:
  Evaluator(sim::Engine engine, Protocol protocol, EvaluatorOptions options);

  // Evaluate every candidate on round `round` of the protocol's trials. `purpose` separates the
  // GA's training trials (Stream::trial) from held-out re-evaluation (Stream::held_out).
  std::vector<Evaluation> evaluate(std::span<const Candidate> candidates, std::uint64_t round,
                                   sim::Stream purpose = sim::Stream::trial);
  Evaluation evaluate_one(const Candidate& candidate, std::uint64_t round, sim::Stream purpose = sim::Stream::trial);

  const Protocol& protocol() const { return protocol_; }
  long simulations_run() const { return simulations_; }  // total so far

 private:
  sim::Engine engine_;
  Protocol protocol_;
  EvaluatorOptions options_;
  std::string protocol_toml_;  // for a distributor, made on first use
  long simulations_ = 0;
};

}  // namespace swarmtune::fitness
