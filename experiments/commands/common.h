#pragma once
// What every protocol-driven command (evaluate, evolve, refine, landscape, compare) shares: the
// optional PROTOCOL.toml, --trials, --seed, --threads and --engine; the engine table; checks on
// numeric flags; the JSON form of an evaluation.

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/config.h"
#include "sim/engine.h"
#include "sim/io.h"

namespace swarmtune::cli {

struct ProtocolFlags {
  std::string protocol_path;  // empty: the paper's protocol, built in
  std::optional<int> trials;  // per variant; absent: the protocol's own
  std::uint64_t seed = 1;     // master seed
  int threads = 0;            // 0 = all hardware threads
  std::string engine = "robot";
};

// Adds the positional PROTOCOL.toml and --trials, --seed, --threads, --engine to `command`,
// writing into `flags` (which must outlive the parse, e.g. a shared_ptr the callback holds).
void add_protocol_flags(CLI::App& command, ProtocolFlags& flags);

// Throws std::invalid_argument naming the flag, its value and the allowed range.
void validate(const ProtocolFlags& flags);

// The protocol file or the built-in paper protocol, with --trials applied, validated.
fitness::Protocol resolve_protocol(const ProtocolFlags& flags);
// The parameter space of the protocol file (its [[parameters]], ga/space.h) on GaConfig's
// defaults: the paper's (θ, log10 ρ) without a file or without the table.
ga::GaConfig resolve_space(const ProtocolFlags& flags);
// Seed, threads and engine from the flags; under mpirun, rank 0's distributor (use_distributor).
fitness::EvaluatorOptions evaluator_options(const ProtocolFlags& flags);
// Called once by main(): the MPI job's distributor on rank 0, or nullptr (one process).
void use_distributor(fitness::Distributor* distributor);
// That distributor (nullptr in one process), for objectives that are not an Evaluator's.
fitness::Distributor* distributor();
// A worker rank's jobs for a batch of a program's runs (fitness::Cluster::serve).
std::unique_ptr<fitness::Jobs> program_jobs(const std::string& objective_toml,
                                            std::span<const fitness::Candidate> candidates, std::uint64_t seed,
                                            std::uint64_t round, sim::Stream purpose);

// Engines by name: "robot" is the e-puck simulator. Unknown names throw, listing the valid ones.
std::vector<std::string> engine_names();
sim::Engine make_engine(const std::string& name);

// For every --seed: the text must be a plain decimal unsigned 64-bit integer (0 to
// 18446744073709551615). CLI11 alone wraps "-1" and saturates "1e23" to 2^64 − 1.
CLI::Validator seed_validator();

// A numeric flag must be finite and in [lo, hi]; otherwise std::invalid_argument such as
// "--theta = 1.5: must be in [0, 1]". `what` may add the meaning ("ρ, the density weight").
void check_flag(std::string_view flag, double value, double lo, double hi, std::string_view what = {});
// Finite and ≥ lo: "--rho = -1: must be a finite number >= 0".
void check_flag_at_least(std::string_view flag, double value, double lo, std::string_view what = {});
void check_int_flag(std::string_view flag, long long value, long long lo, long long hi, std::string_view what = {});

// For a command whose --out is a directory of results it writes at its end (refine, compare):
// refuses `dir` when it is not a directory or already holds one of `files`, unless `replace`
// (the command's --replace), and holds DIR/lock for the command's lifetime so that two runs never
// write one directory. Throws std::invalid_argument naming the flag, the directory and the files.
std::unique_ptr<sim::FileLock> claim_out_dir(const std::string& dir, std::initializer_list<const char*> files,
                                             bool replace, std::string_view command);

// A comma-separated list flag (--optimisers, --radii): every item non-empty and no item twice;
// otherwise std::invalid_argument naming the flag, the item and its place.
// A resumed run's stored settings (a JSON object) against the ones given now: the first that
// differs, "budget: 40 in the run, 80 now" (keys of nested objects dotted, the protocol named as
// such), or "" when none does.
std::string first_difference(const nlohmann::json& stored, const nlohmann::json& now, const std::string& prefix = "");
// A --resume of the run in `out` whose settings `record` holds: refused, naming the first
// setting that differs from `now` (or a damaged record), unless they are the same.
void check_resume_settings(const std::string& out, const std::string& record, const nlohmann::json& now);

std::vector<std::string> split_list_flag(std::string_view flag, const std::string& text);

// JSON forms: a summary has fitness, n, s, d, c, T, trials, choices and ci = [low, high]; an
// evaluation has theta, rho, the overall summary's fields at top level, simulations, valid,
// error (when invalid) and variants = [{name, ...summary}].
nlohmann::json to_json(const fitness::FitnessSummary& summary);
nlohmann::json to_json(const fitness::Evaluation& evaluation, const fitness::Protocol& protocol);
// What `evaluate --json` prints (and the Python module's evaluate returns): the evaluation's JSON
// with protocol, seed, engine, threads (0 resolved to the pool's size) and wall_s.
nlohmann::json evaluate_report(const fitness::Evaluation& evaluation, const fitness::Protocol& protocol,
                               const fitness::EvaluatorOptions& options, double wall_s);

// --set KEY=VALUE (repeatable, or comma-separated): the settings an N-dimensional space searches
// (ga/space.h), as the Python module's params take them. theta, rho, unknown keys, non-numbers
// and repeats are refused naming the item; values are checked where a scenario is validated.
std::vector<fitness::Setting> parse_settings(const std::vector<std::string>& items);

// Ctrl-C and SIGTERM for the long runs (evolve, fit-sim): the handler records the signal (and on
// SIGTERM stops a program objective's runs, ga::stop_program_runs); the run loop asks after each
// checkpoint. The same signal a second time kills at once (losing at most the generation in
// progress, like kill -9), the program runs' process groups with it.
void install_interrupt_handler();
int interrupted_signal();  // 0, or the signal received (SIGINT 2, SIGTERM 15)

}  // namespace swarmtune::cli
