#pragma once
// Any program as the objective (refine and compare --objective-command; docs in README.md). One
// evaluation of a candidate runs the program `trials` times, each as
//     /bin/sh -c 'COMMAND --NAME VALUE [--NAME VALUE ...] --seed S'
// (exactly the parameters of the program's space, in its order: values %.17g, integers rounded,
// a categorical's choice as declared; the candidate's `extra`), and reads
// the fitness, higher is better (with --minimize lower: GaConfig::direction, applied outside this
// objective by ga::directed), from the last non-empty line of its standard output; the
// evaluation's fitness is the mean over the runs, its interval mean ± 1.96 standard errors.
//
// Seeds: run k of round r has seed derive_seed(master, {purpose, r, k}), the same for every
// candidate of a round (common random numbers, as the simulator's trials), other for the
// held-out stream. So the objective is deterministic in (candidates, round) if the program is in
// its seed, which is what resume and the comparisons assume.
//
// A run that exits non-zero, is killed, outlives `timeout` seconds (its process group is killed)
// or whose last line is not a finite number makes the evaluation invalid (it ranks last), with an
// error naming the run, its seed, what happened and the tail of its standard error. Runs go in
// parallel on `threads` (0 = all), each in its own process.
//
// A run is its own process group, and is over when the program (the /bin/sh above) exits: its
// answer is what it printed by then. The group is killed with SIGKILL at the deadline, and also
// once the program has exited, so nothing it left in the background outlives the run or holds it
// (a background child that keeps stdout open is not waited for). Only a process that leaves the
// group (setsid, setpgid) escapes. SIGTERM to evolve (stop_program_runs, below) kills every run's
// group at once and stops the engine; in a command that leaves SIGINT and SIGTERM their default
// action (refine, compare), the first run installs a handler that kills the groups and then ends
// the process by the signal as before: no run outlives swarmtune.

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "fitness/evaluator.h"
#include "ga/objective.h"
#include "sim/rng.h"

namespace swarmtune::ga {

struct CommandObjective {
  std::string command;
  int trials = 1;          // runs per evaluation, in [1, 10000]
  double timeout = 600.0;  // s per run, in [0.01, 604800]
  int threads = 0;
  std::uint64_t seed = 1;
  sim::Stream purpose = sim::Stream::trial;
  // Under mpirun, rank 0's distributor: each evaluation's runs go out over the ranks (each rank
  // runs its share on its own `threads`), with the same results as in one process. nullptr: here.
  fitness::Distributor* distributor = nullptr;
};

void validate(const CommandObjective& c);  // throws std::invalid_argument naming the field
Objective command_objective(const CommandObjective& c);

// One round's runs of `candidates` as jobs, trial-major (run k of candidate i is job
// k · candidates + i), each result's value the run's fitness: what command_objective hands to the
// distributor, and what a worker rank makes from the batch it is sent (c.distributor unused).
std::unique_ptr<fitness::Jobs> command_jobs(const CommandObjective& c, std::span<const fitness::Candidate> candidates,
                                            std::uint64_t round);

// For an optimiser that races over single runs (irace in `compare`): instance k is one run of the
// program with the seed of run k of round 0 (so the first `trials` instances are the runs that a
// round-0 evaluation averages over). Each candidate is run once; c.trials is not used. Instances
// are [0, kProgramInstances).
inline constexpr std::size_t kProgramInstances = 100;
InstanceObjective command_instance_objective(const CommandObjective& c);

// What one run printed and how it ended, for the objective and its tests.
struct CommandRun {
  bool ok = false;
  double value = 0.0;
  std::string error;  // why not ok: "exit status 3", "timed out after 2 s", "last line 'x' is not a number"
};
// Throws fitness::Stopped, without starting the program, once program runs are stopped, and
// during a run when they are stopped then (its group killed, its shell reaped).
CommandRun run_command(const std::string& command_line, double timeout);

// Stops every program run of this process: the group of each run in flight is killed at once and
// run_command throws fitness::Stopped there and in every later call, so an objective throws it
// too, as the simulator's evaluator does on a stop request. Async-signal-safe (lock-free atomics
// and kill(2)): what evolve's SIGTERM handler calls (experiments/commands/common.cpp).
void stop_program_runs() noexcept;
bool program_runs_stopped() noexcept;
void resume_program_runs() noexcept;  // undoes the stop, for tests (a stopped swarmtune ends)

}  // namespace swarmtune::ga
