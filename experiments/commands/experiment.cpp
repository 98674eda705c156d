// swarmtune experiment NAME [--quick] [--out DIR] [--threads J] [--seed S] [--readings NAME] [--theta T --rho R]
//                           [--params-from best.json] [--config FILE] [--shard I/N | --merge-trials FILE...]
// The paper's Results, one NAME per figure (experiments/runs/NAME.toml holds its settings).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/data_dir.h"
#include "experiments/commands/landscape_shard.h"
#include "experiments/paper/point_trials.h"
#include "experiments/paper/runs.h"
#include "sim/io.h"
#include "sim/readings.h"
#include "sim/rng.h"
#include "sim/scenario.h"
#include "sim/trace.h"
#include "sim/world.h"

namespace swarmtune::cli {

namespace {

struct ExperimentFlags {
  std::string name;
  bool quick = false;
  std::string out;
  int threads = 0;
  std::uint64_t seed = 1;
  std::optional<double> theta, rho;
  std::string readings;  // "" = sim::kDefaultReadings (fig1: none)
  std::string params_from;
  std::string config;
  bool plot = false;
  std::string targets = "paper";
  std::string targets_from;               // empty: the shipped results/target-size/summary.json
  std::string shard;                      // "" = the whole run
  std::vector<std::string> merge_trials;  // shard files
};

// The experiments whose points are batches of trials (point_trials.h), which --shard splits.
bool shards(const std::string& name) { return name == "fig4c" || name == "fig4d" || name == "fig5c"; }

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// The committed answer of `experiment target-size`: beside the installed run files
// (share/swarmtune/target-size/), else in the source tree's results/.
std::filesystem::path shipped_target_size() {
  const std::filesystem::path installed = data_dir() / "target-size" / "summary.json";
  if (std::filesystem::exists(installed)) return installed;
  const std::filesystem::path source = data_dir().parent_path() / "results" / "target-size" / "summary.json";
  if (std::filesystem::exists(source)) return source;
  throw std::invalid_argument(
      fmt::format("--targets derived: no target-size summary at {} or {}; run `swarmtune "
                  "experiment target-size` and give its summary.json with --targets-from",
                  installed.string(), source.string()));
}

void run_experiment(const ExperimentFlags& f) {
  const paper::Experiment* experiment = paper::find_experiment(f.name);
  if (!experiment) {
    std::string names;
    for (const paper::Experiment& e : paper::experiments()) names += (names.empty() ? "" : ", ") + e.name;
    throw std::invalid_argument(fmt::format("experiment = {}: unknown; valid: {}", f.name, names));
  }
  check_int_flag("--threads", f.threads, 0, 4096, "0 = all hardware threads");
  if (f.theta.has_value() != f.rho.has_value())
    throw std::invalid_argument("--theta and --rho go together: give both or neither");
  if (f.theta) check_flag("--theta", *f.theta, 0.0, 1.0, "θ, the leave probability when alone");
  if (f.rho) check_flag("--rho", *f.rho, 0.0, 1e9, "ρ, the density weight");

  const std::filesystem::path config =
      f.config.empty() ? data_dir() / "runs" / (f.name + ".toml") : std::filesystem::path(f.config);
  paper::Context context{.name = f.name,
                         .quick = f.quick,
                         .out = f.out.empty() ? std::filesystem::path("out") / f.name : std::filesystem::path(f.out),
                         .threads = f.threads,
                         .seed = f.seed,
                         .sets = {},
                         .params_from = f.params_from,
                         .distributor = distributor(),
                         .command = {},
                         .settings = paper::Settings(config, f.quick)};
  // The readings every scenario runs on: --readings, else the default set (sim/readings.h), which
  // the shipped scenario files name too; fig1 runs the paper's model, which has none. The
  // baseline set: --theta/--rho, else the readings' own controller (θ = 1 and ρ* on the
  // calibrated readings, the paper's θ = 1, ρ = 600 on the present ones).
  if (f.name == "fig1" && !f.readings.empty())
    throw std::invalid_argument("--readings: fig1 is the paper's model (swarmtune model), which has no readings");
  const std::string readings =
      f.name == "fig1" ? "" : (f.readings.empty() ? std::string(sim::kDefaultReadings) : f.readings);
  double theta = 1.0, rho = 600.0;
  if (!readings.empty()) {
    const sim::ReadingsPreset& preset = sim::readings_preset(readings, "--readings");
    theta = preset.value("theta"), rho = preset.value("rho");
  }
  context.sets.push_back({"paper", f.theta.value_or(theta), f.rho.value_or(rho), {}, {}, readings});
  if (!f.params_from.empty()) {
    const nlohmann::json best =
        nlohmann::json::parse(sim::read_file(f.params_from, sim::kMaxSettingsBytes), nullptr, false);
    if (best.is_discarded() || !best.contains("theta") || !best.contains("rho") || !best["theta"].is_number() ||
        !best["rho"].is_number())
      throw std::invalid_argument(
          fmt::format("--params-from = {}: needs a JSON object with numbers theta and rho", f.params_from));
    const double ga_theta = best["theta"].get<double>(), ga_rho = best["rho"].get<double>();
    check_flag("--params-from theta", ga_theta, 0.0, 1.0);
    check_flag("--params-from rho", ga_rho, 0.0, 1e9);
    context.sets.push_back({"ga", ga_theta, ga_rho, {}, {}, readings});
  }
  if (f.targets != "paper" && f.targets != "derived")
    throw std::invalid_argument(fmt::format("--targets = {}: must be paper or derived", f.targets));
  std::string targets_from = f.targets_from;
  if (f.targets == "derived") {
    if (f.name == "target-size") throw std::invalid_argument("--targets derived: target-size is what derives them");
    if (targets_from.empty()) targets_from = shipped_target_size().string();
    const std::map<int, double> scale = paper::derived_radius_scale(targets_from);
    for (paper::ParamSet& set : context.sets) set.radius_scale = scale, set.radius_scale_source = targets_from;
  }
  if (!f.shard.empty() || !f.merge_trials.empty()) {
    if (!shards(f.name))
      throw std::invalid_argument(
          fmt::format("{}: {} splits only fig4c, fig4d and fig5c (the others take seconds to "
                      "minutes in one process)",
                      f.shard.empty() ? "--merge-trials" : "--shard", f.name));
    if (!f.shard.empty() && !f.merge_trials.empty())
      throw std::invalid_argument("--shard and --merge-trials: a shard runs trials, the merge joins them; give one");
  }
  if (!f.shard.empty()) {
    const Shard shard = parse_shard(f.shard);
    if (shard.count < 2)
      throw std::invalid_argument(
          fmt::format("--shard = \"{}\": N must be at least 2 (without --shard the run is "
                      "whole)",
                      f.shard));
    if (f.plot) throw std::invalid_argument("--shard and --plot: a shard draws nothing; plot the merged run");
    context.shard_index = shard.index;
    context.shard_count = shard.count;
    context.trials = std::make_shared<paper::TrialStore>();
  }
  if (!f.merge_trials.empty()) {
    context.trials = std::make_shared<paper::TrialStore>();
    for (const std::string& file : f.merge_trials)
      context.trials->read_shard(sim::read_file(file, sim::kMaxSettingsBytes), file);
  }
  context.command = fmt::format("swarmtune experiment {}{}{}{}{}{}{}", f.name, f.quick ? " --quick" : "",
                                f.seed != 1 ? fmt::format(" --seed {}", f.seed) : "",
                                readings.empty() || readings == sim::kDefaultReadings ? "" : " --readings " + readings,
                                f.theta ? fmt::format(" --theta {} --rho {}", *f.theta, *f.rho) : "",
                                f.params_from.empty() ? "" : " --params-from " + f.params_from,
                                f.targets == "derived" ? " --targets derived --targets-from " + targets_from : "");
  fmt::print(stderr, "{}: settings from {}{}, writing into {}\n", f.name, config.string(), f.quick ? " [quick]" : "",
             context.out.string());
  sim::require_writable_dir(context.out.string(), "--out");  // a file or a device there: refused before any run
  // One experiment at a time writes into a folder: a second one into the same --out would have both
  // print "wrote" over files that hold one of them. The lock file goes with the lock.
  const sim::FileLock lock((context.out / "lock").string(),
                           fmt::format("another swarmtune experiment is writing into {}", context.out.string()),
                           sim::FileLock::Release::remove_file);
  if (context.shard_count > 1) {
    // The figure runs in a scratch folder (its partial points are not a result), and this
    // shard's trials go into one file beside it for --merge-trials.
    const std::filesystem::path out = context.out;
    const std::string tag = fmt::format("{}-of-{}", context.shard_index, context.shard_count);
    context.out = out / (".shard-" + tag + "-scratch");
    std::filesystem::remove_all(context.out);
    std::filesystem::create_directories(context.out);
    experiment->run(context);
    std::filesystem::remove_all(context.out);
    const std::filesystem::path file = out / fmt::format("{}.trials-{}.jsonl", f.name, tag);
    paper::write_text(file, context.trials->shard_text(context.shard_index, context.shard_count));
    fmt::print("{}: shard {}/{}: wrote {} ({} points; join the shards with --merge-trials)\n", f.name,
               context.shard_index, context.shard_count, file.string(), context.trials->points());
    return;
  }
  experiment->run(context);
  fmt::print("{}: wrote {}\n", f.name, context.out.string());
  if (f.plot) {
    const std::string script = (data_dir() / "plot_experiments.py").string();
    const std::string cmd =
        fmt::format("/usr/bin/python3 {} {} {}", quote(script), quote(f.name), quote(context.out.string()));
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error(fmt::format("plot failed: {}", cmd));
  }
}

}  // namespace

void add_experiment(CLI::App& app) {
  auto f = std::make_shared<ExperimentFlags>();
  CLI::App* cmd = app.add_subcommand("experiment",
                                     "the paper's Results: fig4ab, fig4c, fig4d, fig5ab, fig5c, table1, fig1, "
                                     "target-size (settings in experiments/runs/NAME.toml)");
  cmd->add_option("name", f->name, "fig4ab | fig4c | fig4d | fig5ab | fig5c | table1 | fig1 | target-size")->required();
  cmd->add_flag("--quick", f->quick, "the small version in the run file's [quick] table (the test suite runs it)");
  cmd->add_option("--out", f->out,
                  "output folder (default out/NAME; results/NAME holds the committed runs, so "
                  "only an explicit --out writes there)");
  cmd->add_option("--threads", f->threads, "worker threads (default 0 = all; results do not depend on it)");
  cmd->add_option("--seed", f->seed, "master seed (default 1)")->check(seed_validator());
  cmd->add_option("--readings", f->readings,
                  "a named set of the simulator's readings for every scenario: " + sim::readings_names() +
                      " (docs/simulator.md; default " + std::string(sim::kDefaultReadings) +
                      ", which the shipped scenario files name too; fig1, the model, has none)");
  cmd->add_option("--theta", f->theta, "θ of the baseline set (default 1)");
  cmd->add_option("--rho", f->rho, "ρ of the baseline set (default: the ρ* of the readings; 600 on the present ones)");
  cmd->add_option("--params-from", f->params_from, "best.json of a GA run: its θ, ρ run side by side as set 'ga'");
  cmd->add_option("--config", f->config,
                  "run file (default runs/NAME.toml of the shipped files: share/swarmtune/ "
                  "next to an installed binary, else experiments/ of the source tree)");
  cmd->add_option("--targets", f->targets,
                  "paper (the paper's radii, default) or derived (every radius, the arena and the duration scaled "
                  "as Table 1 scales them, so the target is the size this simulator prefers, from --targets-from)")
      ->capture_default_str();
  cmd->add_option("--targets-from", f->targets_from,
                  "summary.json of experiment target-size, for --targets derived "
                  "(default: the committed results/target-size/summary.json, wherever the command is run from)");
  cmd->add_flag("--plot", f->plot, "then draw NAME.png with experiments/plot_experiments.py (/usr/bin/python3)");
  cmd->add_option("--shard", f->shard,
                  "I/N: fig4c, fig4d, fig5c only: run trial i of every point where i mod N = I (one of N independent "
                  "processes, e.g. a Slurm job array) into OUT/NAME.trials-I-of-N.jsonl; join them with "
                  "--merge-trials");
  cmd->add_option("--merge-trials", f->merge_trials,
                  "the N shard files of --shard: the figure takes every point's trials from them (none is run) and "
                  "writes the files one process would; give the flags the shards were given")
      ->expected(1, -1);
  cmd->callback([f] { run_experiment(*f); });
}

}  // namespace swarmtune::cli
