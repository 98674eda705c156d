// swarmtune evolve: the paper's generational GA on a protocol, into a resumable run directory.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <mutex>
#include <stop_token>
#include <thread>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/objective_flags.h"
#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/command_objective.h"
#include "ga/config.h"
#include "ga/progress.h"
#include "ga/run.h"
#include "ga/space.h"
#include "sim/engine.h"
#include "sim/io.h"

namespace swarmtune::cli {
namespace {

// The terminal's live bar: redrawn at each generation's end and once a second in between (a
// paper generation is about a minute), saying how long the current generation has run.
class LiveBar {
 public:
  LiveBar() : ticker_([this](std::stop_token stop) { tick(stop); }) {}
  ~LiveBar() { finish(); }

  void update(const ga::ProgressView& view) {
    std::lock_guard lock(mutex_);
    view_ = view;
    have_view_ = true;
    generation_start_ = Clock::now();
    draw();
  }
  // Stops redrawing and ends the bar's line.
  void finish() {
    if (!ticker_.joinable()) return;
    ticker_.request_stop();
    wake_.notify_all();
    ticker_.join();
    std::cerr << "\n" << std::flush;
  }

 private:
  using Clock = std::chrono::steady_clock;
  void tick(std::stop_token stop) {
    std::unique_lock lock(mutex_);
    while (!stop.stop_requested()) {
      wake_.wait_for(lock, std::chrono::seconds(1));
      if (!stop.stop_requested()) draw();
    }
  }
  void draw() {  // mutex_ held
    const double running = std::chrono::duration<double>(Clock::now() - generation_start_).count();
    std::string text = have_view_ ? ga::progress_bar(view_) : std::string("[starting]");
    if (!have_view_ || view_.done < view_.total)
      text += fmt::format("  | generation {} running {}", have_view_ ? view_.done : 0, ga::format_duration(running));
    if (interrupted_signal()) text += "  stopping after this generation…";
    std::cerr << "\r" << text << "\x1b[K" << std::flush;
  }
  std::mutex mutex_;
  std::condition_variable_any wake_;
  ga::ProgressView view_;
  bool have_view_ = false;
  Clock::time_point generation_start_ = Clock::now();
  std::jthread ticker_;  // last: starts after the members it reads exist
};

// On --resume, the best training fitness of the generations already in generations.csv, with its
// point as progress lines show it (the best_NAME columns before best_fitness). The file holds the
// user's values; the result is in the GA's sense (a minimised value negated, as BestSoFar keeps it).
ga::BestSoFar best_in_generations_csv(const std::string& out_dir, ga::Direction direction) {
  ga::BestSoFar best;
  std::istringstream in(sim::read_file(out_dir + "/generations.csv"));
  std::string line;
  std::getline(in, line);  // generation,best_NAME...,best_fitness,...
  std::vector<std::string> names;
  std::size_t fitness_column = 3;
  {
    std::istringstream header(line);
    std::size_t i = 0;
    for (std::string name; std::getline(header, name, ','); ++i) {
      if (name == "best_fitness") {
        fitness_column = i;
        break;
      }
      if (i > 0) names.push_back(name.starts_with("best_") ? name.substr(5) : name);
    }
  }
  const bool paper = names.size() >= 2 && names[0] == "theta" && names[1] == "rho";
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream fields(line);
    for (std::string f; cells.size() <= fitness_column && std::getline(fields, f, ',');) cells.push_back(f);
    if (cells.size() != fitness_column + 1) continue;
    const auto number = [&](std::size_t i) { return std::strtod(cells[i].c_str(), nullptr); };
    std::string point = paper ? fmt::format("theta {:.4f}, rho {:.5g}", number(1), number(2)) : std::string();
    for (std::size_t k = paper ? 2 : 0; k < names.size(); ++k) {
      char* end = nullptr;
      const double v = std::strtod(cells[k + 1].c_str(), &end);
      const bool numeric = !cells[k + 1].empty() && end == cells[k + 1].c_str() + cells[k + 1].size();
      point += fmt::format("{}{} {}", point.empty() ? "" : ", ", names[k],
                           numeric ? fmt::format("{:.5g}", v) : cells[k + 1]);
    }
    best.offer(ga::oriented(number(fitness_column), direction), point, static_cast<std::uint64_t>(number(0)));
  }
  return best;
}

struct EvolveOptions {
  ProtocolFlags common;      // PROTOCOL.toml (or a run's config.toml), --trials, --seed, ...
  ObjectiveFlags objective;  // --objective-command: a program in place of the simulator
  std::string out;
  std::optional<int> generations, population, held_out_trials, reevaluate_top, hall_of_fame;
  std::optional<double> elite_fraction, parent_fraction, mutation_probability, reinit_probability, sigma_theta,
      sigma_rho_gene;
  std::string rho_encoding;  // empty: default (log10) or the stored run's
  std::string sigmas;        // --sigma NAME=SIGMA,...: per-gene mutation σ
  std::string from;          // --from FILE: points for generation 0 (a best.json or a population CSV)
  bool resume = false;
  bool replace = false;
  bool quiet = false;
  bool gzip_evaluations = false;
};

// A flag that sets one [ga] field: given, it overrides the defaults, a config file's [ga] or
// the stored run's.
template <typename T>
struct GaFlag {
  const char* flag;
  std::optional<T> EvolveOptions::*option;
  T ga::GaConfig::*field;
  const char* help;
};

constexpr GaFlag<int> kGaIntFlags[] = {
    {"--generations", &EvolveOptions::generations, &ga::GaConfig::generations,
     "generations (default 1000; on --resume, more extends the run)"},
    {"--held-out-trials", &EvolveOptions::held_out_trials, &ga::GaConfig::held_out_trials,
     "held-out trials per variant for the final re-evaluation (default 1000)"},
    {"--reevaluate-top", &EvolveOptions::reevaluate_top, &ga::GaConfig::reevaluate_top,
     "distinct best of the last generation re-evaluated on held-out trials (default 10)"},
    {"--hall-of-fame", &EvolveOptions::hall_of_fame, &ga::GaConfig::hall_of_fame,
     "re-evaluated genotypes reported in best.json (default 5)"},
};

constexpr GaFlag<double> kGaRealFlags[] = {
    {"--elite-fraction", &EvolveOptions::elite_fraction, &ga::GaConfig::elite_fraction,
     "best fraction cloned into the next generation (default 0.05: 3 of 64)"},
    {"--parent-fraction", &EvolveOptions::parent_fraction, &ga::GaConfig::parent_fraction,
     "children's parents drawn from this best fraction (default 0.7: 45 of 64)"},
    {"--mutation-probability", &EvolveOptions::mutation_probability, &ga::GaConfig::mutation_probability,
     "per gene: Gaussian mutation (default 0.2)"},
    {"--reinit-probability", &EvolveOptions::reinit_probability, &ga::GaConfig::reinit_probability,
     "per gene: re-drawn uniformly, exclusive with mutation (default 0.07)"},
    {"--sigma-theta", &EvolveOptions::sigma_theta, &ga::GaConfig::sigma_theta, "mutation sigma on theta (default 0.1)"},
    {"--sigma-rho-gene", &EvolveOptions::sigma_rho_gene, &ga::GaConfig::sigma_rho_gene,
     "mutation sigma on the rho gene, decades under log10 (default 1.1)"},
};

void apply_ga_flags(const EvolveOptions& o, ga::GaConfig& config) {
  for (const auto& f : kGaIntFlags)
    if (o.*f.option) config.*f.field = *(o.*f.option);
  for (const auto& f : kGaRealFlags)
    if (o.*f.option) config.*f.field = *(o.*f.option);
}

// Held-out runs per finalist for a program when nothing sets them: a program's run may take
// minutes (an ARGoS experiment), where the simulator's 1000 per variant take seconds, so the stage
// follows the training budget: the finalists' runs together a tenth of the training runs, at
// least the runs of one training evaluation and at most kProgramHeldOutRuns each.
constexpr int kProgramHeldOutRuns = 100;
int program_held_out_runs(const ga::GaConfig& ga, int trials) {
  const double training = static_cast<double>(ga.generations) * ga.population * trials;
  const double share = std::round(0.1 * training / std::max(1, ga.reevaluate_top));
  return static_cast<int>(std::clamp(share, static_cast<double>(std::min(trials, kProgramHeldOutRuns)),
                                     static_cast<double>(kProgramHeldOutRuns)));
}

void run_evolve(const EvolveOptions& o, const CLI::App& cmd) {
  validate(o.common);
  check_objective_flags(o.objective, o.common, cmd, /*space_required=*/!o.resume);
  const bool seed_given = cmd.count("--seed") > 0;
  const bool protocol_given = !o.common.protocol_path.empty() || o.common.trials.has_value();
  ga::RunSpec spec;
  spec.out_dir = o.out;
  spec.resume = o.resume;
  spec.replace = o.replace;
  if (o.resume && o.replace) throw std::invalid_argument("give --resume or --replace, not both");
  // A file or a device named as the run directory is refused before any work.
  if (!o.resume) sim::require_writable_dir(o.out, "--out");
  spec.gzip_evaluations = o.gzip_evaluations;
  spec.seed = o.common.seed;
  spec.engine = o.common.engine;
  const bool engine_given = cmd.count("--engine") > 0;
  fitness::Protocol protocol;
  // --objective-command, a program run's config.toml ([objective]) or a stored program run: the
  // program is the objective, over the space of --space (θ and ρ alone without it).
  std::optional<ga::ProgramObjective> program;
  if (o.objective.given()) program = ga::ProgramObjective{o.objective.command, o.objective.trials, o.objective.timeout};
  // A PROTOCOL file may be a run's config.toml: its [ga] and [run] are the settings (flags
  // given override them), so the file a run writes repeats the run.
  std::optional<ga::RunConfigFile> file;
  std::string ga_from;                   // the file the [ga] settings came from, to name it in a refusal
  bool held_out_follows_budget = false;  // a new program run with no held-out size given
  if (!o.common.protocol_path.empty()) {
    file = ga::parse_run_config(sim::read_file(o.common.protocol_path, sim::kMaxSettingsBytes), o.common.protocol_path);
    if (file->program) {
      if (o.common.trials)
        throw std::invalid_argument(fmt::format(
            "--trials and {}: it is a program's run ([objective]); its runs per evaluation are objective.trials",
            o.common.protocol_path));
      if (engine_given)
        throw std::invalid_argument(fmt::format(
            "--engine and {}: it is a program's run ([objective]); the program is the engine", o.common.protocol_path));
      program = file->program;
    } else {
      if (o.common.trials) fitness::override_trials(file->protocol, *o.common.trials);
      fitness::validate(file->protocol);
    }
  }
  if (o.resume) {
    // The stored run is the configuration. Flags given again must agree with it (the run loop
    // checks), except --generations, which may extend the run, and --threads.
    const ga::StoredRun stored = ga::read_stored_run(o.out);
    const bool stored_program = stored.engine == ga::kProgramEngine;
    if (stored_program && !program && (protocol_given || engine_given))
      throw std::invalid_argument(fmt::format(
          "{} is a program's run (--objective-command): PROTOCOL, --trials and --engine do not apply; resume it "
          "with: swarmtune evolve --out {} --resume",
          o.out, o.out));
    if (stored_program && !program) program = ga::parse_program_toml(stored.protocol_toml, o.out + "/checkpoint.json");
    spec.ga = file ? file->ga : !o.objective.space.empty() ? command_space(o.objective) : stored.ga;
    ga_from = file                         ? o.common.protocol_path
              : !o.objective.space.empty() ? o.objective.space
                                           : o.out + "/checkpoint.json";
    if (!seed_given) spec.seed = file && file->seed ? *file->seed : stored.seed;
    if (!engine_given) spec.engine = file && file->engine ? *file->engine : stored.engine;
    if (!program)
      protocol = file             ? file->protocol
                 : protocol_given ? resolve_protocol(o.common)
                                  : fitness::parse_protocol(stored.protocol_toml, o.out + "/checkpoint.json");
  } else if (file) {
    protocol = file->protocol;
    spec.ga = file->ga;
    ga_from = o.common.protocol_path;
    if (!seed_given && file->seed) spec.seed = *file->seed;
    if (!engine_given && file->engine) spec.engine = *file->engine;
  } else if (program) {
    const SpaceFile space = read_space_file(o.objective);
    spec.ga = space.space;
    ga_from = o.objective.space;
    // Unless --held-out-trials or the --space file's [ga] says otherwise (set after the flags,
    // which change the training budget it follows).
    held_out_follows_budget = !o.held_out_trials && !space.sets_held_out_trials;
  } else {
    protocol = resolve_protocol(o.common);
  }
  apply_ga_flags(o, spec.ga);
  apply_direction_flags(o.objective, spec.ga);  // over a file's [ga] or the stored run's, which check_same_run checks
  if (o.population) {
    spec.ga.population = *o.population;
    // The default finalist counts (10 re-evaluated, 5 kept) shrink with a small population.
    if (!o.resume && spec.ga.population >= 1 && !o.reevaluate_top && !o.hall_of_fame) {
      spec.ga.reevaluate_top = std::min(spec.ga.reevaluate_top, spec.ga.population);
      spec.ga.hall_of_fame = std::min(spec.ga.hall_of_fame, spec.ga.reevaluate_top);
    }
  }
  if (!o.rho_encoding.empty()) {
    spec.ga.rho_encoding = ga::parse_rho_encoding(o.rho_encoding, "--rho-encoding");
    if (spec.ga.rho_encoding == ga::RhoEncoding::linear && !o.resume)
      spec.ga.bounds.rho_gene_max = 1e9;  // ρ itself, in the paper's [0, 1e9]
  }
  if (!o.sigmas.empty()) ga::apply_sigmas(spec.ga, o.sigmas, "--sigma");
  if (held_out_follows_budget && program && spec.ga.generations >= 1 && spec.ga.population >= 1)
    spec.ga.held_out_trials = program_held_out_runs(spec.ga, program->trials);
  if (!o.from.empty()) {
    // The file's points replace any [[ga.initial]] of a file; the config.toml written records them.
    spec.ga.initial = ga::read_initial_points(o.from, spec.ga);
    if (spec.ga.initial.size() > static_cast<std::size_t>(std::max(spec.ga.population, 0)))
      throw std::invalid_argument(fmt::format("--from {}: {} points, more than the population ({}) holds", o.from,
                                              spec.ga.initial.size(), spec.ga.population));
  } else if (o.resume) {
    // Generation 0 is in the checkpoint: the stored run's points stand whatever file gave the [ga].
    spec.ga.initial = ga::read_stored_run(o.out).ga.initial;
  }
  ga::validate(spec.ga);
  // Named as given: the flag, or the [ga] key of the file it came from.
  check_int_flag(o.held_out_trials ? std::string("--held-out-trials")
                 : ga_from.empty() ? std::string("ga.held_out_trials")
                                   : ga_from + ": ga.held_out_trials",
                 spec.ga.held_out_trials, 1, program ? 10'000 : 1'000'000,
                 program ? "held-out runs of the program per finalist" : "held-out trials per variant");

  fitness::Protocol held_protocol = protocol;
  std::unique_ptr<fitness::Evaluator> training, held_out;  // the simulator's, when it is the objective
  ga::Objective training_objective, held_out_objective;
  if (program) {
    spec.engine = ga::kProgramEngine;
    spec.protocol_toml = ga::program_toml(*program);
    spec.deduplicate = true;  // every candidate of a generation meets the same seeds
    training_objective = program_objective(*program, spec.seed, o.common.threads, sim::Stream::trial, program->trials);
    held_out_objective =
        program_objective(*program, spec.seed, o.common.threads, sim::Stream::held_out, spec.ga.held_out_trials);
  } else {
    spec.protocol_toml = fitness::protocol_to_toml(protocol);
    spec.deduplicate = protocol.common_random_numbers;
    fitness::override_trials(held_protocol, spec.ga.held_out_trials);
    fitness::EvaluatorOptions options = evaluator_options(o.common);
    options.seed = spec.seed;
    options.engine = spec.engine;  // the stored run's on --resume
    const sim::Engine engine = make_engine(spec.engine);
    // SIGTERM (what a scheduler sends before it kills) stops a batch between trials, on every MPI
    // rank: a training generation is then dropped (the checkpoint before it kept), the held-out
    // stage redone on resume. Ctrl-C lets the generation or the stage finish, as documented.
    options.stop_requested = [] { return interrupted_signal() == SIGTERM; };
    training = std::make_unique<fitness::Evaluator>(engine, protocol, options);
    held_out = std::make_unique<fitness::Evaluator>(engine, held_protocol, options);
    training_objective = ga::evaluator_objective(*training);
    held_out_objective = ga::evaluator_objective(*held_out, sim::Stream::held_out);
  }
  // Simulations (or runs of the program) per evaluation, in training and in the held-out stage.
  const long per_evaluation = program ? program->trials : fitness::total_trials(protocol);
  const long per_held_out = program ? spec.ga.held_out_trials : fitness::total_trials(held_protocol);

  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  std::unique_ptr<LiveBar> bar;
  ga::RunHooks hooks;
  hooks.stop_requested = [] { return interrupted_signal() != 0; };
  ga::BestSoFar best_so_far = o.resume ? best_in_generations_csv(o.out, spec.ga.direction) : ga::BestSoFar{};
  // The final stage's cost, so that the ETA covers it too: the finalists on the held-out trials.
  const long held_out_simulations = static_cast<long>(spec.ga.reevaluate_top) * per_held_out;
  double simulations_per_second = 0.0;
  hooks.on_generation = [&](const ga::GenerationReport& report) {
    // Invalid evaluations score nothing; say why, or a search that sees only NaN looks fine.
    if (report.stats && report.stats->invalid > 0)
      std::cerr << fmt::format("evolve: warning: generation {}: {} of {} evaluations invalid ({})\n",
                               report.generations_done - 1, report.stats->invalid, report.stats->ranked.size(),
                               sim::one_line(report.first_invalid))
                << std::flush;
    if (o.quiet) return;
    ga::ProgressView view = ga::progress_view(report, best_so_far);
    simulations_per_second = view.simulations_per_second;
    if (view.simulations_per_second > 0)
      view.eta_seconds += static_cast<double>(held_out_simulations) / view.simulations_per_second;
    if (bar) bar->update(view);
    else std::cerr << ga::progress_line(view) << "\n" << std::flush;
  };
  std::chrono::steady_clock::time_point held_out_start;
  hooks.on_held_out = [&](int candidates) {
    if (bar) bar->finish();
    held_out_start = std::chrono::steady_clock::now();
    if (o.quiet) return;
    const long sims = static_cast<long>(candidates) * per_held_out;
    std::cerr << fmt::format("held-out stage: re-evaluating the best {} genotypes on {} ({} {}{})\n", candidates,
                             program ? fmt::format("{} held-out runs each", spec.ga.held_out_trials)
                                     : fmt::format("{} held-out trials per variant", spec.ga.held_out_trials),
                             sims, program ? "runs of the program" : "simulations",
                             simulations_per_second > 0
                                 ? ", about " + ga::format_duration(static_cast<double>(sims) / simulations_per_second)
                                 : std::string());
  };
  hooks.on_held_out_progress = [&](int done, int total) {
    if (o.quiet) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - held_out_start).count();
    std::cerr << fmt::format("held-out stage: {}/{} genotypes, {}, eta {}{}\n", done, total,
                             ga::format_duration(elapsed), ga::format_duration(elapsed / done * (total - done)),
                             interrupted_signal() && done < total ? " (stopping: Ctrl-C)" : "")
              << std::flush;
  };

  if (!o.quiet) {
    const std::string engine_text =
        program
            ? fmt::format(
                  "the program '{}'{} over {} (a simulation is one run of it, time-out {} s; held-out: {} runs per "
                  "finalist, the best {}{})",
                  program->command, spec.ga.direction == ga::Direction::minimize ? " minimised (lower is better)" : "",
                  fmt::join(ga::parameter_names(spec.ga), ", "), program->timeout, spec.ga.held_out_trials,
                  spec.ga.reevaluate_top,
                  held_out_follows_budget ? fmt::format(", a tenth of the training runs, at most {}; "
                                                        "--held-out-trials sets it",
                                                        kProgramHeldOutRuns)
                                          : "")
            : "engine " + spec.engine;
    std::cerr << fmt::format(
        "evolve: {} genotypes × {} generations (numbered 0 to {}), {} {} per evaluation, {}, seed {}, into {}{}\n",
        spec.ga.population, spec.ga.generations, spec.ga.generations - 1, per_evaluation,
        program ? (per_evaluation == 1 ? "run" : "runs") : "simulations", engine_text, spec.seed, spec.out_dir,
        o.resume ? " (resuming)" : "");
    if (!o.generations && !o.resume && spec.ga.generations == ga::GaConfig{}.generations)
      std::cerr << (program ? fmt::format("evolve: no --generations given: the paper's {} (up to {} runs of the "
                                          "program); Ctrl-C stops after a generation, --resume continues\n",
                                          spec.ga.generations,
                                          static_cast<long>(spec.ga.generations) * spec.ga.population * per_evaluation)
                            : fmt::format("evolve: no --generations given: the paper's {} (hours on 2 cores with the "
                                          "paper's protocol: 3.9 h for results/heldout/ga-seed1); Ctrl-C stops after "
                                          "a generation, --resume continues\n",
                                          spec.ga.generations));
    if (!o.resume && !spec.ga.initial.empty())
      std::cerr << fmt::format("evolve: generation 0 starts from {} point{} of {} (the rest drawn uniformly)\n",
                               spec.ga.initial.size(), spec.ga.initial.size() == 1 ? "" : "s",
                               o.from.empty() ? ga_from : o.from);
    const std::uint64_t first = o.resume ? ga::read_stored_run(o.out).generations_done : 0;
    if (!terminal && first < static_cast<std::uint64_t>(spec.ga.generations))
      std::cerr << fmt::format("evolve: generation {} running ({} genotypes × {} {})\n", first, spec.ga.population,
                               per_evaluation, program ? "runs" : "simulations")
                << std::flush;
  }
  install_interrupt_handler();
  if (terminal && !o.quiet) bar = std::make_unique<LiveBar>();
  const ga::RunOutcome outcome = ga::run_evolution(spec, training_objective, held_out_objective, hooks);
  if (bar) bar->finish();
  if (outcome.was_complete) {
    const nlohmann::json best = nlohmann::json::parse(sim::read_file(spec.out_dir + "/best.json"), nullptr, false);
    const auto shown = [&best](const std::string& key) {
      if (!best.is_object() || !best.contains(key)) return std::string("?");
      if (best[key].is_number()) return fmt::format("{:.5g}", best[key].get<double>());
      return best[key].is_string() ? best[key].get<std::string>() : std::string("?");
    };
    std::string point;
    for (const std::string& name : ga::parameter_names(spec.ga))
      point += fmt::format("{}{} = {}", point.empty() ? "" : ", ", name, shown(name));
    std::cout << fmt::format(
        "{}: the run is complete ({} generations, best.json written): {}, "
        "held-out fitness {}; nothing to do. To extend it: swarmtune evolve --out {} --resume "
        "--generations N (N > {})\n",
        spec.out_dir, outcome.generations_done, point, shown("fitness"), spec.out_dir, outcome.generations_done);
    return;
  }
  if (outcome.stopped_in_held_out) {
    std::cerr << fmt::format(
        "interrupted in the held-out stage: all {} generations are checkpointed in {}; "
        "resume (which re-runs the held-out stage) with\n"
        "  swarmtune evolve --out {} --resume\n",
        outcome.generations_done, spec.out_dir, spec.out_dir);
    throw CLI::RuntimeError(128 + (interrupted_signal() != 0 ? interrupted_signal() : SIGINT));
  }
  if (!outcome.finished) {
    const std::string dropped =
        outcome.stopped_mid_generation
            ? fmt::format(" (generation {} was stopped part-way and is run again)", outcome.generations_done)
            : std::string();
    std::cerr << fmt::format(
        "interrupted: {} of {} generations are checkpointed in {}{}; resume with\n"
        "  swarmtune evolve --out {} --resume\n",
        outcome.generations_done, spec.ga.generations, spec.out_dir, dropped, spec.out_dir);
    // The shell's convention for death by a signal: 128 + its number (130 SIGINT, 143 SIGTERM).
    throw CLI::RuntimeError(128 + (interrupted_signal() != 0 ? interrupted_signal() : SIGINT));
  }
  const ga::HallOfFameEntry& best = outcome.hall_of_fame.front();
  const std::string point = ga::answer_text(best.candidate, spec.ga);
  // The outcome ranks higher first; the user reads the program's own values.
  const fitness::Evaluation answer = ga::oriented(best.held_out, spec.ga.direction);
  // An invalid held-out evaluation has no fitness (best.json says null): say so, not 0.0000.
  const std::string held = answer.valid
                               ? fmt::format("held-out fitness {:.4f}, 95% CI [{:.4f}, {:.4f}] over {} {}",
                                             answer.overall.fitness, answer.overall.ci_low, answer.overall.ci_high,
                                             answer.overall.trials, program ? "runs" : "trials")
                               : fmt::format("held-out evaluation invalid ({})", sim::one_line(answer.error));
  std::cout << fmt::format("best: {}; {} (training fitness {:.4f}); {} training {}; {}/best.json\n", point, held,
                           ga::oriented(best.training_fitness, spec.ga.direction), outcome.simulations,
                           program ? "runs of the program" : "simulations", spec.out_dir);
}

}  // namespace

void add_evolve(CLI::App& app) {
  auto options = std::make_shared<EvolveOptions>();
  CLI::App* cmd = app.add_subcommand(
      "evolve",
      "tune a problem's parameters (the paper's theta, rho by default) with the paper's generational "
      "GA; resumable run directory");
  add_protocol_flags(*cmd, options->common);
  add_objective_flags(*cmd, options->objective);
  cmd->get_option("protocol")
      ->description(
          "PROTOCOL.toml, or a run's config.toml (its [ga] and [run] as the settings; flags override "
          "them) (default: the paper's protocol, built in)");
  cmd->add_option("--out", options->out,
                  "run directory (config.toml, generations.csv, "
                  "evaluations.jsonl, best.json, checkpoint.json)")
      ->required();
  cmd->add_option("--population", options->population, "genotypes per generation (default 64)");
  cmd->add_option("--from", options->from,
                  "warm start: generation 0 holds the points of FILE (a best.json of evolve or refine, or a "
                  "population CSV with a header of the space's parameter names; docs/parameters.md), the rest drawn "
                  "uniformly; recorded in config.toml ([[ga.initial]])");
  cmd->add_option("--rho-encoding", options->rho_encoding, "log10 (default) or linear");
  cmd->add_option("--sigma", options->sigmas,
                  "per-gene mutation sigma, NAME=SIGMA[,NAME=SIGMA...] in gene units (theta, rho and "
                  "the [[parameters]] of the file)");
  for (const auto& f : kGaIntFlags) cmd->add_option(f.flag, (*options).*f.option, f.help);
  for (const auto& f : kGaRealFlags) cmd->add_option(f.flag, (*options).*f.option, f.help);
  cmd->add_flag("--resume", options->resume, "continue the run in --out from its checkpoint");
  cmd->add_flag("--replace", options->replace,
                "start afresh over a run already in --out (its files are overwritten); without it a "
                "fresh run into a directory holding a run's files is refused");
  cmd->add_flag("--quiet", options->quiet, "no progress output");
  cmd->add_flag("--gzip-evaluations", options->gzip_evaluations,
                "also keep evaluations.jsonl.gz, rewritten before every checkpoint, to commit a long run "
                "compressed; kept up to date whenever the run directory holds one, and a --resume restores "
                "a missing evaluations.jsonl from it");
  cmd->callback([options, cmd] { run_evolve(*options, *cmd); });
}

}  // namespace swarmtune::cli
