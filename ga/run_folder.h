#pragma once
// The run folder and its checkpoint (the files ga/run.h lists; docs/architecture.md, "A run
// folder and its resume"): opening a folder for a fresh run or a resume, with every check a
// resume makes before it cuts a file; the lines each generation and the held-out stage append;
// the checkpoint written after each generation; best.json. Internal to the ga library: the run
// loop (run.cpp) and the held-out stage (held_out_stage.cpp) write through it.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "fitness/evaluator.h"
#include "ga/generational.h"
#include "ga/run.h"
#include "sim/io.h"

namespace swarmtune::ga {

// What checkpoint.json holds: the run's identity (configuration, seed, protocol, engine), the
// generation to evaluate next, and the lengths of the two append-only files at that point.
struct Checkpoint {
  std::string ga_toml;
  std::uint64_t seed = 0;
  std::string protocol_toml;
  std::string engine;
  GaState state;                 // the generation to evaluate next
  std::vector<Ranked> last_top;  // best distinct genotypes of the generation before
  long simulations = 0;
  double wall_seconds = 0.0;
  std::uintmax_t csv_bytes = 0;
  std::uintmax_t jsonl_bytes = 0;
  // FNV-1a 64 of those first csv_bytes and jsonl_bytes (sim/checksum.h), so that a resume keeps
  // only rows that are byte for byte what the run wrote; absent from checkpoints written before
  // they were added (a resume then computes them from what it keeps).
  std::optional<std::uint64_t> csv_hash, jsonl_hash;
};

class RunFolder {
 public:
  // Opens spec.out_dir for spec: with spec.resume, reads the checkpoint, checks it against spec
  // and verifies the files before cutting them back to it (restoring evaluations.jsonl from its
  // gzip copy when a clone has only that); otherwise starts generation 0, refusing to replace
  // another run's files unless spec.replace. Writes config.toml, and holds DIR/lock until
  // destroyed. Throws std::runtime_error naming the file and what disagrees.
  explicit RunFolder(const RunSpec& spec);
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

  // A resumed run that had already finished and whose files check out: nothing to redo.
  bool complete() const { return complete_; }
  Checkpoint& checkpoint() { return c_; }

  // Generation `state.generation`'s lines: every genotype to evaluations.jsonl (rank, clone),
  // then its row to generations.csv with the checkpoint's simulations and wall time so far.
  void append_generation(const GaState& state, const GenerationStats& stats,
                         std::span<const fitness::Evaluation> evaluations);
  // The gzip copy refreshed, then the checkpoint written atomically: the generation is kept.
  void commit();
  // The held-out stage's lines (one per finalist of the checkpoint's last_top, in that order).
  void append_held_out(std::span<const fitness::Evaluation> scored);
  // best.json, atomically: the hall of fame's first entry with the run's totals and the hall.
  void write_best(const RunOutcome& outcome, std::size_t reevaluated);

 private:
  void refresh_gz();
  void resume();
  void start_afresh();

  const RunSpec& spec_;
  std::string dir_, csv_path_, jsonl_path_, gz_path_;
  bool keep_gz_ = false;
  bool complete_ = false;
  Checkpoint c_;
  std::unique_ptr<sim::FileLock> lock_;  // DIR/lock
};

}  // namespace swarmtune::ga
