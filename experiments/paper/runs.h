#pragma once
// The paper's experiments as a library (swarmtune::paper): the command line (`swarmtune
// experiment`, experiments/commands/experiment.cpp) only parses flags into a Context and prints;
// the Python module and the MPI backend can call the same functions.
//
// What every experiment shares: its settings file (experiments/runs/NAME.toml,
// with a [quick] table laid over the top level for --quick), the parameter sets it runs side by
// side (θ = 1, ρ = 600 and the GA's best when --params-from names one), a parallel batch runner
// on TBB whose results never depend on the thread count, progress lines on stderr, and the
// resumable point table (one CSV row per finished point, reused on restart when its key matches).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#include "fitness/evaluator.h"
#include "sim/scenario.h"

namespace swarmtune::paper {

class TrialStore;  // point_trials.h

// A run file's settings: the top-level keys, with --quick's [quick] table laid over them.
// Every getter names the file and key when the key is missing or of the wrong type.
class Settings {
 public:
  Settings(const std::filesystem::path& path, bool quick);
  double number(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  int integer(const std::string& key) const;
  int integer(const std::string& key, int fallback) const;
  std::string text(const std::string& key) const;
  std::vector<double> numbers(const std::string& key) const;
  std::vector<int> integers(const std::string& key) const;
  bool has(const std::string& key) const;
  // A path from the file, relative to the file's own folder.
  std::filesystem::path path(const std::string& key) const;
  const std::filesystem::path& file() const { return file_; }
  nlohmann::json as_json() const { return values_; }  // the resolved settings, for summary.json

 private:
  const nlohmann::json& at(const std::string& key) const;
  std::filesystem::path file_;
  nlohmann::json values_;
};

struct ParamSet {
  std::string label;  // "paper" (θ = 1, ρ = 600 or --theta/--rho) or "ga" (--params-from)
  double theta = 1.0;
  double rho = 600.0;
  // --targets derived: per group size, the factor by which every resource radius (and the arena
  // and duration with them, as Table 1 scales) is multiplied so the target is the size this
  // simulator prefers (experiment target-size); empty = the paper's.
  std::map<int, double> radius_scale;
  std::string radius_scale_source;  // the summary.json it came from, for messages
  // --readings: a preset of sim/readings.h applied to every scenario before θ and ρ; "" = the
  // run file's scenarios as they are.
  std::string readings;
};

struct Context {
  std::string name;  // fig4ab, fig4c, ...
  bool quick = false;
  std::filesystem::path out;  // output folder
  int threads = 0;            // 0 = all
  std::uint64_t seed = 1;
  std::vector<ParamSet> sets;
  std::string params_from;  // "" = none given
  // Under mpirun, rank 0's: the trials of Figures 4C, 4D and 5C go out over the ranks
  // (point_trials.h). nullptr: every run in this process.
  fitness::Distributor* distributor = nullptr;
  // --shard I/N (shard_count > 1): only trial i of every point of Figures 4C, 4D and 5C where
  // i mod N = I is run, into `trials`; what the figure makes of the partial points is not its
  // result (the command writes it nowhere), and Figure 4C's scans run to their last ratio.
  // --merge-trials (shard_count 1, `trials` set): every point's trials are taken from `trials`.
  int shard_index = 0, shard_count = 1;
  std::shared_ptr<TrialStore> trials{};
  std::string command;  // the command line that regenerates this, for summary.json
  Settings settings;
};

// Table 1 of the paper, row by row (group size, target radius m, arena radius m, duration s).
struct Table1Row {
  int robots;
  double target_radius, arena_radius, duration;
};
const std::vector<Table1Row>& table1();
const Table1Row& table1_row(int robots);  // throws naming the group size if not in Table 1

// The Table 1 scenario for `robots` (file pattern from the settings key `scenario_pattern`, e.g.
// "../scenarios/table1_{:03}.toml"), with θ, ρ of `set`.
sim::Scenario table1_scenario(const Context& context, int robots, const ParamSet& set);
sim::Scenario with_params(sim::Scenario scenario, const ParamSet& set);
// Group size → radius factor from the summary.json of `experiment target-size`; throws naming the
// file and what is wrong.
std::map<int, double> derived_radius_scale(const std::string& path);

// Seed of one trial: derive_seed(master, {tag(name), keys...}). Keys are stable values (group
// size, ratio in millionths, trial), never positions in a list, so that adding a point to a sweep
// leaves the others' trials unchanged. Both parameter sets share trials (common random numbers).
std::uint64_t trial_seed(const Context& context, std::initializer_list<std::uint64_t> keys);
std::uint64_t ratio_key(double ratio);  // llround(ratio · 1e6)

// Progress on stderr: "fig4c: [paper] N = 20, ratio 1.30: 12/30 trials, 4.1 s". Thread-safe,
// at most one line every few seconds while a batch runs, and one when it ends.
class Progress {
 public:
  Progress(std::string name, std::string what, std::size_t total);
  void tick();
  void finish();
  const std::string& what() const { return what_; }
  // All `total` runs done, with `note` after the count (", 12 on other ranks").
  void finish_all(const std::string& note);

 private:
  void print(std::size_t done, const std::string& where = "");
  std::string name_, what_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_;
};

// Runs job(i) for i in [0, n) on `threads` TBB workers, each result in its own slot: byte-identical
// at any thread count. job must be safe to call concurrently.
template <class R>
std::vector<R> run_batch(int threads, std::size_t n, const std::function<R(std::size_t)>& job, Progress& progress) {
  std::vector<R> out(n);
  fitness::run_units(
      n, threads, {},
      [&](std::size_t i) {
        out[i] = job(i);
        progress.tick();
      },
      [](std::size_t) {});
  progress.finish();
  return out;
}

// A CSV of finished points: a header and one row per point, the first `key_columns` columns
// being the point's identity (set, θ, ρ, sizes, trials, seed...). Rows already in the file whose
// key matches are reused on restart; every add() rewrites the file atomically. Beside it,
// PATH.settings.json records what made the rows (`provenance`: the run file's resolved settings,
// the seed, the simulator's fingerprint); a file whose rows were made otherwise (or whose record
// is missing) is refused with std::invalid_argument naming what differs, so that a --quick run
// never mixes its rows into a full run's table. Lists of points (ratios, sizes) may differ.
class PointTable {
 public:
  PointTable(std::filesystem::path path, std::vector<std::string> columns, std::size_t key_columns,
             nlohmann::json made_by);
  // The stored row with this key, or nullptr. `key` holds the first key_columns fields as text.
  const std::vector<std::string>* find(const std::vector<std::string>& key) const;
  void add(std::vector<std::string> row);  // replaces a row with the same key
  std::size_t reused() const { return reused_; }
  const std::vector<std::vector<std::string>>& rows() const { return rows_; }
  std::size_t column(const std::string& name) const;  // index of a column; throws if absent

 private:
  void save() const;
  std::filesystem::path path_;
  nlohmann::json provenance_;
  std::vector<std::string> columns_;
  std::size_t key_columns_;
  std::vector<std::vector<std::string>> rows_;
  mutable std::size_t reused_ = 0;
};

// A point table's text as PointTable reads it back: whether its first line is `columns`, the
// rows that can be reused (every cell what its column holds, counts adding up to the trials),
// and how many others there were, the first of them named by line and column. Pure: the fuzzer
// (fuzz/table_fuzz.cpp) and the table itself use it.
struct PointRows {
  bool header_matches = false;
  std::vector<std::vector<std::string>> rows;
  std::size_t bad = 0;
  std::string first_bad;  // "line 7: column 12 (other) = '13': ..."; "" when bad == 0
};
PointRows parse_point_rows(std::string_view text, const std::vector<std::string>& columns);
// A table's text as PointTable writes it: the header, then one line per row.
std::string point_table_text(const std::vector<std::string>& columns,
                             const std::vector<std::vector<std::string>>& rows);
// The columns of Figure 4C's choice points and of Figures 4D and 5C's time points.
const std::vector<std::string>& choice_columns();
const std::vector<std::string>& time_columns();

// What made a point table's rows: the resolved settings, the seed and simulator_fingerprint().
nlohmann::json provenance(const Context& context);
// A hash of a short reference simulation's trace (the built-in Figure 4A scenario, 300 s, seed
// 1): it changes whenever the simulator's behaviour does, with no version number to keep.
std::string simulator_fingerprint();

// Number formatting for CSV cells: shortest round-trip form; NaN as "nan", +∞ as "inf".
std::string cell(double value);
double parse_cell(const std::string& text);

void write_json(const std::filesystem::path& path, const nlohmann::json& value);
void write_text(const std::filesystem::path& path, const std::string& text);
nlohmann::json json_number(double value);  // NaN/∞ become null (JSON has neither)

// The experiments, as data: name, one line on what it reproduces, and the function that runs it
// (writing its CSVs and summary.json into context.out).
struct Experiment {
  std::string name;
  std::string what;
  void (*run)(Context& context);
};
const std::vector<Experiment>& experiments();
const Experiment* find_experiment(const std::string& name);  // nullptr if unknown

// The analysis shared by the figures, tested on its own.
// The paper's rule for a trial's choice: the resource holding the most robots at the end of an
// occupancy row (time, then one count per resource); equal counts choose neither. -1 = none.
int chosen_at_end(std::span<const double> row, int resources);
// What every summary.json opens with: experiment, command, seed, settings, parameter sets.
nlohmann::json common_summary(const Context& context);
// A list of numbers in one CSV cell, ';'-separated, each in cell() form; split_values inverts it.
std::string join_values(const std::vector<double>& values);
std::vector<double> split_values(const std::string& text);

void run_fig4ab(Context& context);
void run_fig5ab(Context& context);
void run_fig4c(Context& context);
void run_fig4d(Context& context);
void run_fig5c(Context& context);
void run_table1(Context& context);
void run_fig1(Context& context);
void run_target_size(Context& context);

}  // namespace swarmtune::paper
