#pragma once
// The MPI backend. `mpirun -np K swarmtune COMMAND ...` runs COMMAND on rank 0 (the optimiser,
// the files, the output) and the simulations of every batch (or a program's runs, with
// --objective-command) on all K ranks, rank 0 included,
// each rank on its own TBB threads. A batch's jobs — (candidate, variant, trial) indices of a
// fitness::BatchPlan — are handed out in chunks that shrink as the batch drains (a rank asks for
// more when it is done, so a slow node takes fewer), and every result comes back to its index:
// the evaluations, hence every file, are the bytes of a single-process run with the same seed,
// at any K and any thread count.
//
// Faults. A rank that dies (a lost node, kill -9) makes mpirun end the whole job with a non-zero
// exit and its own message naming the rank; a run directory's per-generation checkpoint then
// lets `--resume` (with or without mpirun) recompute at most the generation that was in flight.
// A worker that is stopped (SIGSTOP, a suspended node) or hung sends no heartbeat (a worker
// running a chunk sends one every 0.5 s): once a rank that holds work has been silent for
// SWARMTUNE_MPI_TIMEOUT seconds (default 300, at least 2), rank 0 prints one error naming the
// rank and its jobs and ends the job (MPI_Abort); a run folder then resumes as above.
// A worker that cannot run what it was sent (a protocol it cannot parse, an unknown engine)
// reports the message to rank 0, whose evaluate() throws it, so the command fails with that one
// line and the job ends. A failing simulation is not a fault: it is the evaluation's error, as in
// one process.
//
// Without a launcher in the environment (no mpirun, no srun) Cluster is one process alone and
// makes no MPI call at all, so the binary runs as it always did.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>

#include "fitness/evaluator.h"
#include "sim/engine.h"

namespace swarmtune::fitness {

// Engines by the name EvaluatorOptions::engine carries; throws for an unknown one.
using EngineFactory = std::function<sim::Engine(const std::string& name)>;
// Jobs that are not a simulator engine's batch, by the name a Distributor::Batch's `engine`
// carries: kProgramJobs, a program's runs (ga/command_objective.h), from the [objective] table rank
// 0 sent; kPointJobs, one point's trials of a figure (experiments/paper/point_trials.h). Each is
// made from the batch's text (its protocol_toml), the candidates and the batch's seed, round and
// stream, and throws for a text it cannot use.
using JobsFactory = std::function<std::unique_ptr<Jobs>(const std::string& text, std::span<const Candidate> candidates,
                                                        std::uint64_t seed, std::uint64_t round, sim::Stream purpose)>;
using JobKinds = std::map<std::string, JobsFactory, std::less<>>;
inline constexpr const char* kProgramJobs = "program";
inline constexpr const char* kPointJobs = "paper-point";

class Cluster {
 public:
  // MPI_Init when started by an MPI launcher. Throws when launched with several ranks by a
  // binary built without MPI (each rank would run the whole command and write the same files).
  Cluster(int& argc, char**& argv);
  ~Cluster();  // rank 0 tells the workers to stop; MPI_Finalize
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool is_worker() const { return rank_ != 0; }

  // On rank 0 of a job with more than one rank: what EvaluatorOptions::distributor takes.
  // Otherwise nullptr (every simulation in this process).
  Distributor* distributor();

  // A worker rank's whole life: run the chunks rank 0 sends until it says stop; returns the
  // process's exit code. A batch whose engine names one of `kinds` is made by its factory; any
  // other is a simulator engine's (`make_engine`) batch of a protocol. A kind this binary's
  // workers lack fails with one message naming it.
  int serve(const EngineFactory& make_engine, const JobKinds& kinds = {});

  // Rank 0's message traffic so far (zero without workers), for measuring the backend.
  struct Traffic {
    std::uint64_t bytes_sent = 0, bytes_received = 0, messages = 0, jobs_remote = 0, jobs = 0;
    std::uint64_t heartbeats = 0;  // the workers' "still running" messages, not in `messages`
  };
  Traffic traffic() const;

  struct State;  // MPI's part (fitness/cluster.cpp)

 private:
  int rank_ = 0, size_ = 1;
  std::unique_ptr<State> state_;
};

}  // namespace swarmtune::fitness
