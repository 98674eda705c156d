#pragma once
// irace (López-Ibáñez et al.'s iterated racing, Debian's r-cran-irace) driving swarmtune.
//
// An irace INSTANCE is one trial of the protocol: a variant and a trial index, written
// "VARIANT/TRIAL" ("larger/17"). Its simulation's seed is the evaluator's training seed of that
// trial on round 0 (fitness::trial_seed with Stream::trial), so irace's instances are the very
// trials `swarmtune evaluate --seed S` averages over, and an instance is deterministic: the
// scenario says deterministic = 1 and irace's own per-run seed is not used. The COST of a
// configuration on an instance is −fitness of that one trial, n·(1 − s/T)·(d/T)·c with n, c ∈
// {0, 1}, in [−1, 0]; irace minimises the mean cost over the instances it raced on, which is the
// mean per-trial fitness (not the protocol's product of means: the held-out re-evaluation of
// irace's elite uses the protocol's fitness).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/objective.h"
#include "ga/space.h"
#include "sim/engine.h"

namespace swarmtune::ga {

struct IraceInstance {
  std::size_t variant = 0;
  int trial = 0;
};

// "VARIANT/TRIAL"; the parse throws std::invalid_argument naming `field`, the text and the valid
// variants and trial range.
std::string instance_name(const fitness::Protocol& protocol, const IraceInstance& instance);
IraceInstance parse_instance(const fitness::Protocol& protocol, std::string_view text,
                             std::string_view field = "INSTANCE");

struct IraceCost {
  double cost = 0.0;  // −fitness of the trial; 0 (fitness 0, the worst) when invalid
  bool valid = true;
  std::string error;  // why the simulation failed, when it did
};

// One simulation of `candidate` on `instance` (training trial seeds of master seed `seed`).
IraceCost instance_cost(const sim::Engine& engine, const fitness::Protocol& protocol, std::uint64_t seed,
                        const fitness::Candidate& candidate, const IraceInstance& instance);

struct IraceSetupOptions {
  long max_experiments = 2000;  // irace's budget: runner calls, one simulation each
  std::uint64_t seed = 1;       // the trials' master seed (the runner's --seed)
  std::string engine = "robot";
  std::string binary;  // the swarmtune the target-runner script runs
  int parallel = 1;    // runner processes irace keeps going at once
  // An N-dimensional space's parameters after θ and log10 ρ (ga/space.h), one parameters.txt line
  // each, in value units: irace type r or i (",log" under a log scale), switch "--NAME=".
  std::vector<Parameter> declared{};
};

// The files of an irace scenario directory, by name: parameters.txt (θ and log10 ρ over the
// GA's gene box, then options.declared), instances.txt (every variant × trial of the protocol, variants interleaved), protocol.toml
// (the protocol, resolved), target-runner (a sh script: swarmtune irace-runner with the
// protocol, seed and engine fixed; a relative binary path is taken from the script's folder, and
// $SWARMTUNE overrides it) and scenario.txt (naming the others, maxExperiments, deterministic).
// Throws std::invalid_argument naming the field when a variant's name cannot be an instance
// name (letters, digits, '_', '-', '.' only) or an option is out of range.
std::map<std::string, std::string> irace_setup_files(const fitness::Protocol& protocol,
                                                     const IraceSetupOptions& options);

// Every instance of the protocol, variants interleaved (larger/0, smaller/0, larger/1, ...) so
// that any prefix is balanced over the variants: the order of irace-setup's instances.txt.
std::vector<IraceInstance> irace_instances(const fitness::Protocol& protocol);

// instance_cost as an InstanceObjective on irace_instances(protocol): instance k of a batch is
// one simulation per candidate, scored by that trial's fitness (not the cost). The engine and
// protocol are copied; the simulations run on the calling thread.
InstanceObjective instance_objective(sim::Engine engine, fitness::Protocol protocol, std::uint64_t seed);

// The fewest experiments irace 3.5 accepts for two real parameters with its default racing
// settings ("Insufficient budget: ... at least '96'"): refused here, before irace is started.
inline constexpr long kIraceMinExperiments = 96;

}  // namespace swarmtune::ga
