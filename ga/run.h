#pragma once
// A GA run on disk (docs/architecture.md, "A run folder and its resume"). DIR holds
//   config.toml        the resolved configuration: protocol, [ga], [run], every default written
//   generations.csv    one row per generation (wall_seconds, the last column, is the only one
//                      that differs between repeats of a run); a declared setting adds a
//                      best_NAME column after best_rho; a program's run has best_NAME for each
//                      of its parameters and no n, s, d, c
//   (evaluations.jsonl and best.json likewise: one key per parameter, its value)
//   evaluations.jsonl  every genotype evaluated: phase "train" per generation, then "held_out"
//   best.json          the answer: the re-evaluated best with its 95% CI and the hall of fame
//   checkpoint.json    after every generation, written atomically
//   lock               flock'd while a process runs in DIR, so two never write one run
//
// Resume is exact because (1) generation g's breeding draws only from derive_seed(seed, ga, g),
// so the checkpoint needs no RNG state, only the population it produced; (2) the objective is
// deterministic in (candidates, generation); (3) the checkpoint records the byte lengths of the
// two append-only files, and resuming cuts them back to those lengths, dropping whatever a
// killed generation had appended. Each generation appends its rows, flushes, then replaces the
// checkpoint, so kill -9 loses at most the generation in progress.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fitness/protocol.h"
#include "ga/config.h"
#include "ga/generational.h"
#include "ga/objective.h"

namespace swarmtune::ga {

struct RunSpec {
  GaConfig ga;
  std::uint64_t seed = 1;
  std::string out_dir;
  bool resume = false;
  std::string protocol_toml;     // resolved protocol, or with engine "program" the objective's
                                 // [objective] table (program_toml); written to config.toml and
                                 // the checkpoint, must match on resume
  bool deduplicate = true;       // evaluate equal genotypes once per generation (needs CRN)
  std::string engine = "robot";  // names what the objective simulates; must match on resume
  // Also keep evaluations.jsonl.gz, a gzip copy of evaluations.jsonl rewritten (atomically) before
  // every checkpoint, so that a long run can be committed compressed. Implied when the directory
  // already holds one. A resume whose evaluations.jsonl is missing restores it from the copy.
  bool gzip_evaluations = false;
  // A fresh run (resume false) into a directory that already holds a run's files, with or without
  // a checkpoint, replaces them only when this is set (evolve --replace); otherwise it is refused
  // so that no result is lost to a mistyped --out.
  bool replace = false;
};

struct GenerationReport {
  const GenerationStats* stats = nullptr;     // its fitnesses as the GA ranks them (higher is better)
  Direction direction = Direction::maximize;  // how progress_view turns them into the user's values
  fitness::Candidate best;                    // this generation's best by training fitness
  std::string best_point;                     // and its parameters as progress lines show them (point_text)
  std::uint64_t generations_done = 0;         // including this one
  std::uint64_t generations_total = 0;
  long simulations = 0;          // whole run so far, training only
  double wall_seconds = 0.0;     // whole run so far, across resumes
  double session_seconds = 0.0;  // since this process started the run
  long session_simulations = 0;
  std::uint64_t session_generations = 0;
  // Why this generation's first invalid evaluation is invalid ("" when every one is valid).
  std::string first_invalid;
};

struct RunHooks {
  // Asked after each checkpoint; true stops the run there (Ctrl-C).
  std::function<bool()> stop_requested;
  std::function<void(const GenerationReport&)> on_generation;
  // Called before the held-out re-evaluation starts, with the number of candidates.
  std::function<void(int candidates)> on_held_out;
  // Called after each candidate's held-out evaluation (done of total). stop_requested is asked
  // after each one too: the held-out stage is re-run whole on --resume.
  std::function<void(int done, int total)> on_held_out_progress;
};

// Its fitnesses as the GA ranks them: for a minimised objective negated (oriented() gives the
// user's values back).
struct HallOfFameEntry {
  Genotype genotype;
  fitness::Candidate candidate;
  double training_fitness = 0.0;  // in the last generation
  fitness::Evaluation held_out;
};

struct RunOutcome {
  bool finished = false;                // false: stopped early, resumable
  bool stopped_in_held_out = false;     // stopped during the final held-out re-evaluation
  bool stopped_mid_generation = false;  // the training objective threw fitness::Stopped: the
                                        // generation in flight was dropped, not checkpointed
  bool was_complete = false;            // --resume of a finished run: nothing was redone;
                                        // the answer is the run's best.json
  std::uint64_t generations_done = 0;
  long simulations = 0;  // training
  long held_out_simulations = 0;
  std::vector<HallOfFameEntry> hall_of_fame;  // best first, by held-out fitness
};

// Runs (or, with spec.resume, continues) the GA in spec.out_dir. A resume must match the stored
// seed, engine, protocol and breeding configuration; it may change generations (to extend the
// run) and held_out_trials, reevaluate_top and hall_of_fame (the final answer only). A resume of a
// finished run (best.json present) with nothing changed returns at once with was_complete set,
// hall_of_fame empty. `training` is called with the
// generation as round; `held_out` once at the end with round 0 on trials the run never used.
// Throws std::runtime_error on I/O problems or a resume that does not match the stored run.
RunOutcome run_evolution(const RunSpec& spec, const Objective& training, const Objective& held_out,
                         const RunHooks& hooks = {});

// What a run directory's checkpoint says: enough to rebuild the spec for --resume.
struct StoredRun {
  GaConfig ga;
  std::uint64_t seed = 0;
  std::string protocol_toml;
  std::string engine;
  std::uint64_t generations_done = 0;
};
bool has_checkpoint(const std::string& out_dir);
// The files of a run that `out_dir` holds (checkpoint.json, config.toml, best.json, and
// generations.csv, evaluations.jsonl[.gz] when they hold more than a run killed before its first
// checkpoint leaves: a header, an empty log), by name; empty when it holds none.
std::vector<std::string> run_files_in(const std::string& out_dir);
StoredRun read_stored_run(const std::string& out_dir);
// The same from a checkpoint's text (`path` names it in messages): every field is checked
// (types, ranges, population size and gene bounds against its own [ga] table, the checksum);
// throws std::runtime_error naming the file and the field.
StoredRun parse_stored_run(std::string_view checkpoint_text, const std::string& path);

// The point of a best.json (an evolve or refine answer): for the paper's space theta, rho and each
// declared setting; for a program's space each of its parameters, by name (a categorical's choice
// as text). One std::invalid_argument naming `path` for anything that is not a JSON object with
// those finite numbers or choices.
fitness::Candidate parse_best_json(std::string_view text, const std::string& path, const GaConfig& space = {});

// A population file, one of the two kinds evolve --from reads (docs/parameters.md): CSV, a header
// naming every parameter of the space (any order; the paper's theta, rho and its declared
// settings), then one point per line, a value per name: a number (ρ itself, not its log), a
// categorical's choice as declared (unquoted, so a choice holding a comma cannot be given); blank
// lines are skipped. Returns the points' values in the space's order. Throws
// std::invalid_argument "<path>: line L: NAME = VALUE: <what is allowed>" (ga::named_point).
std::vector<std::vector<double>> parse_population_csv(std::string_view text, const std::string& path,
                                                      const GaConfig& space);
// The points of evolve --from FILE: a best.json of evolve or refine (a JSON object: its answer,
// one point) or a population file; checked against the space, the messages naming `path`.
std::vector<std::vector<double>> read_initial_points(const std::string& path, const GaConfig& space);

// Any program as the objective (evolve --objective-command, ga/command_objective.h): what its run
// folder records in place of a protocol, engine "program". As TOML, the [objective] table:
//   [objective]
//   command = "CMD"   # run as /bin/sh -c 'CMD --NAME V [--NAME V ...] --seed S'
//   trials = 1        # runs per evaluation in training, in [1, 10000]
//   timeout = 600     # seconds a run may take, in [0.01, 604800]
// The space is the [ga] table's, its [[parameters]] named as the program takes them.
inline constexpr const char* kProgramEngine = "program";
struct ProgramObjective {
  std::string command;
  int trials = 1;
  double timeout = 600.0;
};
std::string program_toml(const ProgramObjective& p);
// The [objective] table of `toml_text`; throws std::invalid_argument naming `source` and the
// field (objective.command, objective.trials, objective.timeout) for a missing, mistyped or
// out-of-range value or an unknown key.
ProgramObjective parse_program_toml(std::string_view toml_text, const std::string& source);

// The resolved configuration file: protocol first (its top-level keys, numbers written
// shortest round-trip), then [ga] and [run]. `swarmtune evolve` reads it back
// (parse_run_config): the same file repeats the same run.
std::string config_toml(const RunSpec& spec);

// An evolve run's configuration file: config_toml's output, or any protocol file with optional
// [ga] and [run] tables. The protocol (fitness::parse_run_protocol), the [ga] table
// (parse_ga_config: unknown keys refused, missing ones at their defaults) and what [run] gives:
// seed (an integer >= 0, or a decimal string above 2^63 − 1), engine, deduplicate. A file with an
// [objective] table is a program's run (engine "program"): no protocol, `program` set, the [ga]
// space's parameters named freely. Throws std::invalid_argument naming `source`, the field, the
// value and what is allowed.
struct RunConfigFile {
  fitness::Protocol protocol;
  std::optional<ProgramObjective> program;
  GaConfig ga;
  std::optional<std::uint64_t> seed;
  std::optional<std::string> engine;
  std::optional<bool> deduplicate;
};
RunConfigFile parse_run_config(std::string_view toml_text, const std::string& source);

}  // namespace swarmtune::ga
