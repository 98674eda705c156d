// swarmtune fit-sim: the calibration of the simulator's readings to the paper's published
// behaviour (docs/calibration.md), searched with the project's GA into a resumable run folder.

#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/data_dir.h"
#include "experiments/paper/calibration.h"
#include "experiments/paper/runs.h"
#include "fitness/protocol.h"
#include "ga/config.h"
#include "ga/progress.h"
#include "ga/run.h"
#include "sim/io.h"
#include "sim/readings.h"
#include "sim/world.h"

namespace swarmtune::cli {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

struct FitSimFlags {
  std::string config;
  std::string out;
  bool resume = false;
  bool replace = false;
  bool quick = false;
  bool quiet = false;
  std::optional<int> generations, population;
  int threads = 0;
  std::uint64_t seed = 1;
  // --score: the loss of given controllers and readings at the confirmation counts, nothing searched.
  bool score = false;
  std::vector<double> rhos;
  std::vector<std::string> settings;
};

paper::CalibrationCounts counts_of(const paper::Settings& s, const std::string& prefix) {
  paper::CalibrationCounts c;
  c.capacity_runs = s.integer(prefix + "capacity_runs");
  c.fig4b_trials = s.integer(prefix + "fig4b_trials");
  c.inset_trials = s.integer(prefix + "inset_trials");
  c.fig5b_trials = s.integer(prefix + "fig5b_trials");
  return c;
}

paper::CalibrationSetup setup_of(const paper::Settings& s) {
  // The search is over the present readings, whatever readings the shipped scenario files name
  // (their arenas, resources and counts are what the targets take from them): a candidate sets
  // the readings it searches, and --score without --set scores the present simulator.
  const auto scenario = [&s](const std::string& key) {
    sim::Scenario sc = sim::load_scenario(s.path(key).string());
    sim::apply_readings(sc, "present");
    if (s.has("duration")) sc.duration = s.number("duration");
    sim::validate(sc);
    return sc;
  };
  paper::CalibrationSetup setup;
  setup.capacity10 = scenario("capacity10_scenario");
  setup.capacity20 = scenario("capacity20_scenario");
  setup.fig4a = scenario("fig4a_scenario");
  setup.inset = scenario("inset_scenario");
  setup.fig5 = scenario("fig5_scenario");
  setup.small_radius = s.number("small_radius");
  setup.discriminated_ratios = s.numbers("discriminated_ratios");
  setup.random_ratios = s.numbers("random_ratios");
  return setup;
}

// points.jsonl: one line per evaluated candidate (phase, round, index, then paper::point_json).
// Append-only; a line cut short by a kill is dropped when the file is opened again. A generation
// re-run on --resume appends its lines again, with the same content (the loss is deterministic).
class PointLog {
 public:
  explicit PointLog(fs::path path) : path_(std::move(path)) {
    if (fs::exists(path_)) {
      const std::string text = sim::read_file(path_.string());
      // rfind gives npos without a newline, and npos + 1 == 0: nothing whole to keep.
      const std::size_t keep = text.empty() || text.back() == '\n' ? text.size() : text.rfind('\n') + 1;
      if (keep != text.size()) fs::resize_file(path_, keep);
    }
    out_.open(path_, std::ios::app);
    if (!out_) throw std::runtime_error(fmt::format("{}: cannot open for appending", path_.string()));
  }
  void add(const std::string& phase, std::uint64_t round, std::span<const fitness::Candidate> candidates,
           const std::vector<paper::CalibrationPoint>& points) {
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < points.size(); ++i) {
      Json j = {{"phase", phase}, {"round", round}, {"index", i}};
      j.update(paper::point_json(candidates[i], points[i]));
      out_ << j.dump() << "\n";
    }
    out_.flush();
    if (!out_) throw std::runtime_error(fmt::format("{}: write failed", path_.string()));
  }

 private:
  fs::path path_;
  std::ofstream out_;
  std::mutex mutex_;
};

std::string candidate_key(const fitness::Candidate& c) {
  std::string key = fmt::format("{}|{}", c.theta, c.rho);
  for (const fitness::Setting& s : c.extra) key += fmt::format("|{}={}", s.key, s.value);
  return key;
}

Json summary_of(const FitSimFlags& f, const paper::CalibrationSetup& setup, const ga::RunOutcome& outcome,
                const std::map<std::string, paper::CalibrationPoint>& confirmed, const std::string& command) {
  Json summary;
  summary["what"] = "the simulator's readings fitted to the paper's published behaviour (docs/calibration.md)";
  summary["command"] = command;
  summary["seed"] = f.seed;
  summary["generations"] = outcome.generations_done;
  summary["training_simulations"] = outcome.simulations;
  summary["confirmation_simulations"] = outcome.held_out_simulations;
  Json fame = Json::array();
  for (const ga::HallOfFameEntry& h : outcome.hall_of_fame) {
    const auto it = confirmed.find(candidate_key(h.candidate));
    if (it == confirmed.end()) continue;
    Json entry = paper::point_json(h.candidate, it->second);
    entry["training_loss"] = -h.training_fitness;
    fame.push_back(entry);
  }
  summary["hall_of_fame"] = fame;
  if (outcome.hall_of_fame.empty()) return summary;
  const ga::HallOfFameEntry& best = outcome.hall_of_fame.front();
  const auto it = confirmed.find(candidate_key(best.candidate));
  if (it == confirmed.end()) return summary;
  const paper::CalibrationPoint& point = it->second;
  // The readings the figures are then run with: every setting of the calibrated Figure 4A
  // scenario (the searched ones and those held), and the measured c_ref.
  sim::Scenario calibrated = setup.fig4a;
  for (const fitness::Setting& s : best.candidate.extra) sim::apply_setting(calibrated, s.key, s.value);
  calibrated.controller.theta = best.candidate.theta;
  calibrated.controller.rho = best.candidate.rho;
  calibrated.controller.density = sim::DensityMode::fixed_reference;
  calibrated.controller.c_ref = point.c_ref;
  Json readings = Json::object();
  for (std::string_view key : sim::setting_keys()) readings[std::string(key)] = sim::setting_value(calibrated, key);
  summary["theta"] = best.candidate.theta;
  summary["rho"] = best.candidate.rho;
  summary["readings"] = readings;
  summary["c_ref"] = point.c_ref;
  const sim::World world(calibrated, {});
  summary["rho_conventions"] = {
      {"crowded (D = events / c_ref)", best.candidate.rho},
      {"events_max (D = events / e_max)", paper::rho_events_max(best.candidate.rho, point.c_ref, world.e_max)},
      {calibrated.controller.leave_unit == sim::LeaveUnit::per_second
           ? "Q per decision, same leave probability at D = 1"
           : "Q per second, same leave probability at D = 1",
       paper::rho_other_unit(best.candidate.rho, calibrated.controller.leave_unit, world.decision_seconds)}};
  summary["confirmation"] = paper::point_json(best.candidate, point);
  summary["scenario"] = sim::scenario_to_toml(calibrated);
  return summary;
}

// --score: one JSON line per ρ, θ = 1 and the --set readings (the present simulator's where none
// is given), on the confirmation counts and seeds (held-out stream, round 0): the same trials a
// fit-sim run with the same --seed confirms its answer on, so the two compare pairwise.
void score_points(const FitSimFlags& f, const paper::CalibrationSetup& setup, const paper::CalibrationCounts& confirm) {
  if (f.rhos.empty()) throw std::invalid_argument("--score needs --rho R[,R...]");
  if (!f.out.empty()) throw std::invalid_argument("--score writes to standard output: give no --out");
  std::vector<fitness::Candidate> candidates;
  const std::vector<fitness::Setting> extra = parse_settings(f.settings);
  for (double rho : f.rhos) {
    check_flag("--rho", rho, 0.0, 1e9, "ρ, the density weight");
    candidates.push_back({1.0, rho, extra});
  }
  const auto points = paper::score_candidates(setup, confirm, candidates, f.seed, sim::Stream::held_out, 0, f.threads);
  for (std::size_t i = 0; i < points.size(); ++i)
    std::cout << paper::point_json(candidates[i], points[i]).dump() << "\n";
}

void run_fit_sim(const FitSimFlags& f, const CLI::App& cmd) {
  check_int_flag("--threads", f.threads, 0, 4096, "0 = all hardware threads");
  const fs::path config = f.config.empty() ? data_dir() / "runs" / "fit-sim.toml" : fs::path(f.config);
  const paper::Settings settings(config, f.quick);
  const paper::CalibrationSetup setup = setup_of(settings);
  const paper::CalibrationCounts search = counts_of(settings, "search_");
  const paper::CalibrationCounts confirm = counts_of(settings, "confirm_");
  paper::validate(setup, search);
  paper::validate(setup, confirm);
  if (f.score) return score_points(f, setup, confirm);
  if (!f.rhos.empty() || !f.settings.empty()) throw std::invalid_argument("--rho and --set go with --score");
  if (f.out.empty()) throw std::invalid_argument("--out is required (the run folder), unless --score");

  ga::RunSpec spec;
  spec.out_dir = f.out;
  spec.resume = f.resume;
  spec.replace = f.replace;
  if (f.resume && f.replace) throw std::invalid_argument("give --resume or --replace, not both");
  spec.seed = f.seed;
  spec.engine = "calibration";
  spec.gzip_evaluations = true;
  if (f.resume && cmd.count("--seed") == 0) spec.seed = ga::read_stored_run(f.out).seed;
  spec.ga = ga::parse_ga_config(sim::read_file(config.string()), config.string());
  if (f.generations) spec.ga.generations = *f.generations;
  if (f.population) spec.ga.population = *f.population;
  if (f.quick) {
    spec.ga.population = f.population.value_or(settings.integer("population"));
    spec.ga.generations = f.generations.value_or(settings.integer("generations"));
  }
  spec.ga.reevaluate_top = std::min(spec.ga.reevaluate_top, spec.ga.population);
  spec.ga.hall_of_fame = std::min(spec.ga.hall_of_fame, spec.ga.reevaluate_top);
  ga::validate(spec.ga);
  spec.protocol_toml = fitness::protocol_to_toml(paper::calibration_protocol(setup, search));
  spec.deduplicate = true;

  const std::string command =
      fmt::format("swarmtune fit-sim --out {}{}{}{}", f.out, f.config.empty() ? "" : " --config " + f.config,
                  f.quick ? " --quick" : "", f.seed != 1 ? fmt::format(" --seed {}", f.seed) : "");
  fs::create_directories(f.out);
  PointLog log(fs::path(f.out) / "points.jsonl");
  std::map<std::string, paper::CalibrationPoint> confirmed;
  // Training and confirmation differ only in their counts, seed stream and log phase; the
  // confirmed points are also kept for summary.json.
  const auto objective = [&](const paper::CalibrationCounts& counts, sim::Stream stream, const char* phase) {
    return [&, stream, phase](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
      const auto points = paper::score_candidates(setup, counts, candidates, spec.seed, stream, round, f.threads);
      log.add(phase, round, candidates, points);
      std::vector<fitness::Evaluation> out;
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (stream == sim::Stream::held_out) confirmed[candidate_key(candidates[i])] = points[i];
        out.push_back(paper::to_evaluation(candidates[i], points[i]));
      }
      return out;
    };
  };
  const ga::Objective training = objective(search, sim::Stream::trial, "train");
  const ga::Objective held_out = objective(confirm, sim::Stream::held_out, "confirm");

  ga::RunHooks hooks;
  hooks.stop_requested = [] { return interrupted_signal() != 0; };
  hooks.on_generation = [&](const ga::GenerationReport& r) {
    if (r.stats && r.stats->invalid > 0)
      std::cerr << fmt::format("fit-sim: warning: generation {}: {} of {} candidates invalid ({})\n",
                               r.generations_done - 1, r.stats->invalid, r.stats->ranked.size(),
                               sim::one_line(r.first_invalid));
    if (f.quiet || !r.stats) return;
    const double per = r.session_generations ? r.session_seconds / static_cast<double>(r.session_generations) : 0.0;
    std::string readings;
    for (const fitness::Setting& s : r.best.extra) readings += fmt::format(", {} {:.4g}", s.key, s.value);
    std::cerr << fmt::format(
                     "fit-sim: generation {}/{}: best loss {:.3f} (rho {:.4g}{}), mean {:.3f}; {} simulations, "
                     "{}, eta {}\n",
                     r.generations_done, r.generations_total, -r.stats->best_fitness, r.best.rho, readings,
                     -r.stats->mean_fitness, r.simulations, ga::format_duration(r.wall_seconds),
                     ga::format_duration(per * static_cast<double>(r.generations_total - r.generations_done)))
              << std::flush;
  };
  hooks.on_held_out = [&](int candidates) {
    if (!f.quiet)
      std::cerr << fmt::format("fit-sim: confirming the best {} on fresh seeds at the confirmation counts\n",
                               candidates);
  };

  if (!f.quiet)
    std::cerr << fmt::format(
        "fit-sim: {} candidates × {} generations, the loss of docs/calibration.md ({} targets), "
        "settings from {}{}, seed {}, into {}{}\n",
        spec.ga.population, spec.ga.generations, 5 + setup.discriminated_ratios.size() + setup.random_ratios.size(),
        config.string(), f.quick ? " [quick]" : "", spec.seed, f.out, f.resume ? " (resuming)" : "");
  install_interrupt_handler();
  const ga::RunOutcome outcome = ga::run_evolution(spec, training, held_out, hooks);
  if (outcome.was_complete) {
    std::cout << fmt::format("{}: the calibration is complete ({} generations); {}/summary.json holds its answer\n",
                             f.out, outcome.generations_done, f.out);
    return;
  }
  if (!outcome.finished) {
    std::cerr << fmt::format("interrupted: {} generations are checkpointed in {}; resume with\n  {} --resume\n",
                             outcome.generations_done, f.out, command);
    throw CLI::RuntimeError(128 + (interrupted_signal() != 0 ? interrupted_signal() : SIGINT));
  }
  const Json summary = summary_of(f, setup, outcome, confirmed, command);
  if (summary.contains("confirmation")) {
    const Json& c = summary["confirmation"];
    std::string readings;
    for (const auto& [k, v] : summary["readings"].items())
      if (k != "theta" && k != "rho") readings += fmt::format(" {}={}", k, v.dump());
    std::cout << fmt::format(
        "best: theta = {}, rho* = {:.5g}; confirmed loss {:.3f}, {} of {} targets met on fresh "
        "seeds; c_ref {:.3f}; readings:{}\n",
        summary["theta"].get<double>(), summary["rho"].get<double>(), c.value("loss", std::nan("")), c.value("met", 0),
        c["terms"].size(), summary["c_ref"].get<double>(), readings);
  }
  paper::write_json(fs::path(f.out) / "summary.json", summary);
  std::cout << fmt::format("{}/summary.json written\n", f.out);
}

}  // namespace

void add_fit_sim(CLI::App& app) {
  auto f = std::make_shared<FitSimFlags>();
  CLI::App* cmd = app.add_subcommand(
      "fit-sim",
      "calibrate the simulator's readings to the paper's published behaviour (docs/calibration.md) with "
      "the GA; resumable run folder");
  cmd->add_option("--config", f->config,
                  "run file (default runs/fit-sim.toml of the shipped files): the targets' "
                  "scenarios and counts, [ga] and the [[parameters]] searched");
  cmd->add_option("--out", f->out,
                  "run folder (config.toml, generations.csv, evaluations.jsonl, points.jsonl, "
                  "checkpoint.json, best.json, summary.json)");
  cmd->add_flag("--resume", f->resume, "continue the run in --out from its checkpoint");
  cmd->add_flag("--replace", f->replace, "start afresh over a run already in --out (its files are replaced)");
  cmd->add_flag("--quick", f->quick, "the small version in the run file's [quick] table (the test suite runs it)");
  cmd->add_option("--generations", f->generations,
                  "generations (default the run file's [ga]; on --resume, more extends it)");
  cmd->add_option("--population", f->population, "candidates per generation (default the run file's [ga])");
  cmd->add_option("--threads", f->threads, "worker threads (default 0 = all; results do not depend on it)");
  cmd->add_option("--seed", f->seed, "master seed (default 1)")->check(seed_validator());
  cmd->add_flag("--quiet", f->quiet, "no progress output");
  cmd->add_flag("--score", f->score,
                "print the loss and every target's measure of theta = 1 with each --rho and the "
                "--set readings, at the confirmation counts (one JSON line each); searches nothing, writes no folder");
  cmd->add_option("--rho", f->rhos, "with --score: rho values, comma-separated")->delimiter(',');
  cmd->add_option("--set", f->settings, "with --score: KEY=VALUE,... readings (default: the present simulator's)");
  cmd->callback([f, cmd] { run_fit_sim(*f, *cmd); });
}

}  // namespace swarmtune::cli
