// swarmtune refine: one optimiser (an NLopt algorithm, pagmo2's cmaes or xnes, "ga" or
// "ga+NAME") under a budget of simulations, from a GA run's best.json or a given point; the
// best-so-far re-evaluated on held-out trials.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/objective_flags.h"
#include "experiments/commands/optimiser_flags.h"
#include "fitness/evaluator.h"
#include "ga/journal.h"
#include "ga/optimiser.h"
#include "ga/run_log.h"
#include "ga/progress.h"
#include "ga/run.h"
#include "ga/space.h"
#include "sim/io.h"

namespace swarmtune::cli {
namespace {

struct RefineOptions {
  ProtocolFlags common;
  OptimiserFlags optimiser;
  std::string from;
  std::optional<double> theta, rho;
  std::string start;  // --start NAME=VALUE,...: a program's start point (the rest at their defaults)
  std::string algorithm;
  long budget = 0;
  int held_out_trials = 100;
  std::string out;
  bool replace = false;
  bool quiet = false;
  bool resume = false;
  ObjectiveFlags objective;
  const CLI::App* command = nullptr;  // which flags were given
};

// What makes a refine run: a resume must be given the same (refine.json in --out).
nlohmann::json run_settings(const RefineOptions& o, const fitness::Protocol& protocol, const fitness::Candidate& start,
                            const ga::GaConfig& space) {
  const nlohmann::json start_json = ga::point_json(start, space);
  return {{"algorithm", o.algorithm},
          {"budget", o.budget},
          {"seed", o.common.seed},
          {"engine", o.common.engine},
          {"protocol", fitness::protocol_to_toml(protocol)},
          {"start", start_json},
          {"held_out_trials", o.held_out_trials},
          {"optimiser", optimiser_settings(o.optimiser)},
          {"objective", objective_settings(o.objective, space.direction)}};
}

// A program's start point: each parameter's default (or the middle of its range, a categorical's
// first choice), then --start NAME=VALUE[,NAME=VALUE...] (a categorical by its choice).
fitness::Candidate program_start(const ga::GaConfig& space, const std::string& list) {
  fitness::Candidate start;
  for (const ga::Parameter& p : space.declared) {
    const double v = p.start_value();
    start.extra.push_back({p.name, v, p.type == ga::ParameterType::categorical ? p.text(v) : std::string()});
  }
  std::string names;
  for (const ga::Parameter& p : space.declared) names += (names.empty() ? "" : ", ") + p.name;
  std::vector<std::string> given;
  for (const ga::Assignment& a : ga::split_assignments(list)) {
    const auto it = std::find_if(space.declared.begin(), space.declared.end(),
                                 [&](const ga::Parameter& p) { return p.name == a.name; });
    if (it == space.declared.end())
      throw std::invalid_argument(
          fmt::format("--start {}: no parameter '{}' in the space (names: {})", a.item, a.name, names));
    if (std::find(given.begin(), given.end(), a.name) != given.end())
      throw std::invalid_argument(fmt::format("--start {}: {} is given twice", a.item, a.name));
    given.push_back(a.name);
    fitness::Setting& setting = start.extra[static_cast<std::size_t>(it - space.declared.begin())];
    const std::string text = a.has_value ? a.item.substr(a.item.find('=') + 1) : std::string();
    if (it->type == ga::ParameterType::categorical) {
      const auto choice = std::find(it->choices.begin(), it->choices.end(), text);
      if (choice == it->choices.end())
        throw std::invalid_argument(fmt::format("--start {}: {} must be one of its choices ({})", a.item, a.name,
                                                fmt::join(it->choices, ", ")));
      setting.value = static_cast<double>(choice - it->choices.begin());
      setting.text = *choice;
      continue;
    }
    if (!a.value || *a.value < it->lo || *a.value > it->hi)
      throw std::invalid_argument(
          fmt::format("--start {}: {} must be a number in its range [{}, {}]", a.item, a.name, it->lo, it->hi));
    setting.value = it->type == ga::ParameterType::integer ? std::round(*a.value) : *a.value;
  }
  return start;
}

fitness::Candidate read_best_json(const std::string& path, const ga::GaConfig& space) {
  try {
    return ga::parse_best_json(sim::read_file(path, sim::kMaxSettingsBytes), "--from " + path, space);
  } catch (const std::runtime_error& e) {  // cannot be read
    throw std::invalid_argument(fmt::format("--from {}: {}", path, e.what()));
  }
}

void run_refine(const RefineOptions& o) {
  check_objective_flags(o.objective, o.common, *o.command);
  const bool program = o.objective.given();  // --objective-command: a program, not the simulator
  const fitness::Protocol protocol = resolve_protocol(o.common);
  const ga::GaConfig space = program ? command_space(o.objective) : resolve_space(o.common);
  const ga::OptimiserOptions options = optimiser_options(o.optimiser, protocol, space);
  const ga::Optimiser optimiser = ga::make_optimiser(o.algorithm, options);
  check_int_flag("--budget", o.budget, 1, 1'000'000'000'000LL, "simulations");
  check_int_flag("--held-out-trials", o.held_out_trials, 0, 1'000'000, "per variant; 0 = none");

  fitness::Candidate start;
  if (program) {
    // A program's parameters are its own: θ and ρ are the paper's flags.
    if (o.theta || o.rho)
      throw std::invalid_argument(
          "--theta/--rho and --objective-command: the program's start point is --start NAME=VALUE,... (or its "
          "parameters' defaults), or --from DIR/best.json");
    if (!o.from.empty() && !o.start.empty()) throw std::invalid_argument("give --from or --start, not both");
    start = o.from.empty() ? program_start(space, o.start) : read_best_json(o.from, space);
  } else if (!o.start.empty()) {
    throw std::invalid_argument("--start is for a program's parameters (--objective-command); give --theta T --rho R");
  } else if (!o.from.empty()) {
    if (o.theta || o.rho) throw std::invalid_argument("give --from or --theta/--rho, not both");
    start = read_best_json(o.from, space);
  } else if (o.theta && o.rho) {
    start = {*o.theta, *o.rho};
    for (const ga::Parameter& p : space.declared) start.extra.push_back({p.name, p.start_value()});
  } else {
    throw std::invalid_argument("give a start point: --from DIR/best.json or --theta T --rho R");
  }
  if (!program) {
    check_flag("--theta", start.theta, 0.0, 1.0, "θ of the start point");
    check_flag("--rho", start.rho, 1.0, 1e9, "ρ of the start point; log10 ρ in [0, 9]");
  }

  // Refuse an --out that cannot be written now, or holds an earlier run's answer, not after the
  // whole optimisation.
  std::unique_ptr<sim::FileLock> lock;
  const nlohmann::json settings = run_settings(o, protocol, start, space);
  if (o.resume) {
    if (o.out.empty()) throw std::invalid_argument("--resume needs the --out of the run to resume");
    if (o.replace) throw std::invalid_argument("--resume and --replace: give one of them");
    lock = claim_out_dir(o.out, {}, false, "refine");
    const std::string record = o.out + "/refine.json";
    if (!std::filesystem::exists(record) || !std::filesystem::exists(o.out + "/journal.jsonl"))
      throw std::invalid_argument(
          fmt::format("--resume: {} holds no refine run to resume (no refine.json and "
                      "journal.jsonl)",
                      o.out));
    check_resume_settings(o.out, record, settings);
  } else if (!o.out.empty()) {
    lock =
        claim_out_dir(o.out, {"best.json", "evaluations.csv", "protocol.toml", "journal.jsonl"}, o.replace, "refine");
  }
  const long cost = program ? o.objective.trials : fitness::total_trials(protocol);
  if (o.budget < cost)
    throw std::invalid_argument(
        fmt::format("--budget = {}: less than one evaluation ({} simulations with this protocol)", o.budget, cost));
  const fitness::EvaluatorOptions eval_options = evaluator_options(o.common);
  const sim::Engine engine = make_engine(o.common.engine);
  fitness::Evaluator training(engine, protocol, eval_options);

  ga::OptimiseRequest request;
  request.budget = o.budget;
  request.simulations_per_evaluation = cost;
  request.seed = o.common.seed;
  request.start = ga::encode(start, options.ga);

  std::cerr << fmt::format(
      "refine: {} from {} with {} simulations ({} per "
      "evaluation), noise {}, seed {}{}\n",
      o.algorithm, program ? ga::point_text(start, space) : fmt::format("theta = {}, rho = {}", start.theta, start.rho),
      o.budget, cost, ga::to_string(options.rounds), o.common.seed,
      program ? fmt::format("; objective: the program '{}' (a simulation is one run of it, time-out {} s)",
                            o.objective.command, o.objective.timeout)
              : std::string());
  const auto started = std::chrono::steady_clock::now();
  // Progress on stderr: a line every 5 s of optimising (and one when it ends), the budget spent
  // and the best training fitness yet.
  // With --out, every objective call goes into journal.jsonl as it returns: a stopped run resumes
  // (--resume) by replaying it, which takes the optimiser back along the same path unsimulated.
  std::unique_ptr<ga::Journal> journal;
  if (!o.out.empty()) {
    if (!o.resume) sim::write_file_atomic(o.out + "/refine.json", settings.dump(2) + "\n");
    journal = std::make_unique<ga::Journal>(o.out + "/journal.jsonl", o.resume);
    if (o.resume)
      std::cerr << fmt::format("refine: resuming {}: {} evaluation calls to replay{}\n", o.out, journal->stored(),
                               journal->dropped_cut_line() ? " (a last line cut short is run again)" : "");
  }
  // Every optimiser maximises: a minimised program reaches it (and the journal) negated.
  const ga::Objective live = ga::directed(
      program ? program_objective(o.objective, o.common.seed, o.common.threads, sim::Stream::trial, o.objective.trials)
              : ga::evaluator_objective(training),
      space.direction);
  const ga::Objective objective = journal ? journal->wrap(live) : live;
  ga::BudgetProgress progress;
  progress.budget = o.budget;
  std::mutex progress_mutex;
  auto last_line = started;
  long printed = -1;  // evaluations at the last line
  const auto print_progress = [&] {
    if (progress.evaluations == printed) return;
    printed = progress.evaluations;
    progress.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    ga::BudgetProgress shown = progress;  // the best kept in the optimiser's sense, shown in the user's
    shown.best = ga::oriented(progress.best, space.direction);
    std::cerr << ga::budget_line("refine", shown) << '\n' << std::flush;
  };
  std::string first_invalid;  // why the first invalid evaluation was, for the error if none is valid
  const ga::Objective watched = [&](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    std::vector<fitness::Evaluation> scored = objective(candidates, round);
    const std::lock_guard guard(progress_mutex);
    for (const fitness::Evaluation& e : scored)
      if (!e.valid && first_invalid.empty()) first_invalid = e.error.empty() ? "no reason given" : e.error;
    if (o.quiet) return scored;
    for (const fitness::Evaluation& e : scored) {
      ++progress.evaluations;
      progress.simulations += e.simulations;
      const double score = ga::score(e);
      if (!std::isnan(score) && (std::isnan(progress.best) || score > progress.best)) {
        progress.best = score;
        progress.point = ga::point_text(e.candidate, space);
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_line >= std::chrono::seconds(5)) {
      last_line = now;
      print_progress();
    }
    return scored;
  };
  const ga::OptimiserRun run = optimiser.run(watched, request);
  if (!o.quiet) print_progress();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (!run.best)
    throw std::runtime_error(fmt::format("no valid evaluation within the budget{}",
                                         first_invalid.empty() ? "" : " (the first: " + first_invalid + ")"));
  const ga::LogEntry& best = run.log[*run.best];
  const fitness::Candidate best_candidate = ga::candidate_of(best, options.ga);
  const double training_fitness = ga::oriented(best.fitness, space.direction);  // the user's value

  nlohmann::json out = {{"algorithm", o.algorithm}};
  if (!program) out["log10_rho"] = best.genes.at(1);  // the paper's ρ as searched
  out.update(nlohmann::json{{"training_fitness", training_fitness},
                            {"fitness", training_fitness},
                            {"evaluations", run.log.size()},
                            {"simulations", run.simulations},
                            {"budget", o.budget},
                            {"seed", o.common.seed},
                            {"engine", program ? std::string("program") : o.common.engine},
                            {"noise", ga::to_string(options.rounds)},
                            {"start", ga::point_json(start, space)},
                            {"stops", run.stops},
                            {"wall_s", wall}});
  if (program) out["objective"] = objective_settings(o.objective, space.direction);
  // Which way "best" was meant; absent: maximize (as every best.json before it).
  if (space.direction == ga::Direction::minimize) out["direction"] = ga::to_string(space.direction);
  out.update(ga::point_json(best_candidate, space));  // the answer's parameters by name (the paper's theta, rho)
  std::string held_text;
  if (o.held_out_trials > 0 && program) {
    const fitness::Evaluation e = program_objective(o.objective, o.common.seed, o.common.threads, sim::Stream::held_out,
                                                    o.held_out_trials)({&best_candidate, 1}, 0)
                                      .front();
    // The simulator's record, less what a program has no notion of (n, s, d, c, T, choices).
    nlohmann::json held = to_json(e, protocol);
    for (const char* key : {"n", "s", "d", "c", "T", "choices", "theta", "rho", "variants"}) held.erase(key);
    held.update(ga::point_json(best_candidate, space));  // the program's own parameters, choices as text
    held["runs"] = e.overall.trials;
    out["held_out"] = std::move(held);
    out["fitness"] = e.overall.fitness;
    held_text = e.valid ? fmt::format("; held-out fitness {:.4f} [{:.4f}, {:.4f}] over {} runs", e.overall.fitness,
                                      e.overall.ci_low, e.overall.ci_high, e.overall.trials)
                        : fmt::format("; held-out evaluation invalid ({})", e.error);
  } else if (o.held_out_trials > 0) {
    fitness::Protocol held = protocol;
    fitness::override_trials(held, o.held_out_trials);
    fitness::Evaluator held_out(engine, held, eval_options);
    const fitness::Evaluation e = held_out.evaluate_one(best_candidate, 0, sim::Stream::held_out);
    out["held_out"] = to_json(e, held);
    out["fitness"] = e.overall.fitness;  // the answer's fitness is the held-out one
    held_text = fmt::format("; held-out fitness {:.4f} [{:.4f}, {:.4f}] over {} trials", e.overall.fitness,
                            e.overall.ci_low, e.overall.ci_high, e.overall.trials);
  }
  const std::string point = ga::answer_text(best_candidate, space);
  std::cout << fmt::format(
      "best: {}; training "
      "fitness {:.4f}{}; {} evaluations, {} simulations in {:.1f} s{}\n",
      point, training_fitness, held_text, run.log.size(), run.simulations, wall,
      o.out.empty() ? "" : "; " + o.out + "/best.json");
  std::cout << std::flush;  // the answer is on screen before anything can fail writing it
  if (!o.out.empty()) {
    sim::write_file_atomic(o.out + "/evaluations.csv", ga::evaluations_csv(run.log, options.ga, options.ga.direction));
    sim::write_file_atomic(o.out + "/best.json", out.dump(2) + "\n");
    if (!program) sim::write_file_atomic(o.out + "/protocol.toml", fitness::protocol_to_toml(protocol));
  }
}

}  // namespace

void add_refine(CLI::App& app) {
  auto options = std::make_shared<RefineOptions>();
  CLI::App* cmd = app.add_subcommand("refine",
                                     "refine a problem's parameters (the paper's theta, rho by default) with an NLopt "
                                     "algorithm (or cmaes, ga, ga+NAME, ...) under a budget of simulations");
  add_protocol_flags(*cmd, options->common);
  add_optimiser_flags(*cmd, options->optimiser);
  cmd->add_option("--from", options->from, "start from a GA run's best.json (theta, rho)");
  cmd->add_option("--theta", options->theta, "start theta in [0, 1]");
  cmd->add_option("--rho", options->rho, "start rho in [1, 1e9]");
  cmd->add_option("--start", options->start,
                  "with --objective-command: the start point, NAME=VALUE[,NAME=VALUE...] (the others at their "
                  "defaults, or the middle of their range)");
  std::string names;
  for (const std::string& n : ga::optimiser_names()) names += (names.empty() ? "" : ", ") + n;
  cmd->add_option("--algorithm", options->algorithm, "one of: " + names)->required();
  cmd->add_option("--budget", options->budget, "simulations (not evaluations)")->required();
  cmd->add_option("--held-out-trials", options->held_out_trials,
                  "held-out trials per variant to re-evaluate the best (default 100; 0 = none)");
  cmd->add_option("--out", options->out,
                  "directory: evaluations.csv, best.json, protocol.toml; refine.json and journal.jsonl for --resume");
  cmd->add_flag("--replace", options->replace, "overwrite the results of an earlier run in --out (refused without it)");
  cmd->add_flag("--quiet", options->quiet, "no progress lines (one every 5 s on stderr by default)");
  cmd->add_flag("--resume", options->resume,
                "continue the stopped run in --out (the same flags again): its journal.jsonl is replayed, then the run "
                "goes on, giving the files of a run that never stopped");
  add_objective_flags(*cmd, options->objective);
  options->command = cmd;
  cmd->callback([options] { run_refine(*options); });
}

}  // namespace swarmtune::cli
