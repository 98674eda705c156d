// swarmtune compare: optimisers side by side under one budget of simulations.
//
// Design (paired): repeat r gives every optimiser the same training trials (one evaluator master
// seed per repeat), the same start point for the local algorithms (uniform in the box) and the
// same optimiser seed, so the optimisers differ only in how they search. Repeats differ in all
// three. The (optimiser, repeat) runs are independent and run side by side, one simulation
// thread each, --threads of them at a time; every run is deterministic, so the output does not
// depend on the thread count.
//
// Each run's best-so-far by TRAINING fitness is taken at a few checkpoints (25/50/75/100% of the
// budget by default) — for irace, whose experiments are single trials, its elite after the last
// iteration finished by then (ga::answer_at; none before its first iteration ends) — and
// re-evaluated on held-out trials (Stream::held_out, round 0, one master
// seed for all): every optimiser's answer is judged on the same fresh trials, and a point chosen
// by several runs is simulated once. Held-out simulations are not charged to any budget.

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/objective_flags.h"
#include "experiments/commands/optimiser_flags.h"
#include "fitness/evaluator.h"
#include "ga/irace.h"
#include "ga/optimiser.h"
#include "ga/journal.h"
#include "ga/repeat_seeds.h"
#include "ga/statistics.h"
#include "sim/io.h"
#include "sim/rng.h"

namespace swarmtune::cli {
namespace {

constexpr double kPaperTheta = 1.0;
const double kPaperLogRho = std::log10(600.0);

struct CompareOptions {
  ProtocolFlags common;
  OptimiserFlags optimiser;
  std::string optimisers = "ga,LN_SBPLX,LN_BOBYQA,LN_NELDERMEAD,GN_CRS2_LM";
  long budget = 800;
  int repeats = 10;
  int held_out_trials = 50;
  int checkpoints = 4;
  std::string landscape;
  double delta = 0.05;
  double region_theta = 0.15;
  double region_log_rho = 0.5;
  std::string out;
  bool replace = false;
  bool resume = false;
  ObjectiveFlags objective;
  const CLI::App* command = nullptr;  // which flags were given
};

// What makes a comparison: a resume must be given the same (compare-settings.json in --out).
// The held-out side (trials, checkpoints, δ, region, landscape) may change: it is recomputed.
nlohmann::json run_settings(const CompareOptions& o, const fitness::Protocol& protocol, ga::Direction direction) {
  return {{"optimisers", o.optimisers},
          {"budget", o.budget},
          {"repeats", o.repeats},
          {"seed", o.common.seed},
          {"engine", o.common.engine},
          {"protocol", fitness::protocol_to_toml(protocol)},
          {"optimiser", optimiser_settings(o.optimiser)},
          {"objective", objective_settings(o.objective, direction)}};
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ','))
    if (!item.empty()) parts.push_back(item);
  return parts;
}

struct LandscapeBest {
  double fitness = std::numeric_limits<double>::quiet_NaN();
  double theta = 0.0, log10_rho = 0.0;
};

// The best row of a landscape CSV (columns theta, log10_rho, fitness by header name). Every row
// must have the header's field count and finite numbers in those columns; otherwise the error
// names the file, the line and the column.
LandscapeBest read_landscape_best(const std::string& path) {
  std::istringstream in(sim::read_file(path));
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("--landscape " + path + ": empty");
  const std::vector<std::string> header = split(line);
  const auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error(fmt::format("--landscape {}: no column {}", path, name));
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t ct = column("theta"), cg = column("log10_rho"), cf = column("fitness");
  LandscapeBest best;
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    std::vector<std::string> cells;
    std::stringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    if (cells.size() != header.size())
      throw std::runtime_error(fmt::format("--landscape {}: line {} has {} fields for the header's {}", path, number,
                                           cells.size(), header.size()));
    // nan: an invalid point's fitness, never the best.
    const auto number_in = [&](std::size_t c, bool nan_allowed) {
      double value = 0.0;
      const std::string& text = cells[c];
      const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (text.empty() || ec != std::errc{} || end != text.data() + text.size() || std::isinf(value) ||
          (std::isnan(value) && !nan_allowed))
        throw std::runtime_error(
            fmt::format("--landscape {}: line {}, column {} ({}) = '{}': must be a finite number{}", path, number,
                        c + 1, header[c], text, nan_allowed ? " or nan" : ""));
      return value;
    };
    const double f = number_in(cf, true), theta = number_in(ct, false), log10_rho = number_in(cg, false);
    if (!std::isnan(f) && (std::isnan(best.fitness) || f > best.fitness)) best = {f, theta, log10_rho};
  }
  if (std::isnan(best.fitness)) throw std::runtime_error("--landscape " + path + ": no rows");
  return best;
}

struct Job {
  std::string optimiser;
  int repeat = 0;
  ga::OptimiserRun run;
  double wall = 0.0;
};

// A point's bits: the values of every parameter of the space.
using Key = std::vector<std::uint64_t>;
Key key_of(const ga::LogEntry& e) {
  Key key;
  for (double v : e.values) key.push_back(std::bit_cast<std::uint64_t>(v));
  return key;
}
// The paper's columns after theta,log10_rho (rho is runs.csv's alone): ",NAME..." of the declared
// settings; a program's parameters by name.
std::string log_names(const ga::GaConfig& space) {
  std::string names;
  for (const ga::Parameter& p : space.declared) names += "," + p.name;
  return ga::is_paper_space(space) ? ",theta,log10_rho" + names : names;
}
std::string log_values(const ga::LogEntry& e, const ga::GaConfig& space) {
  std::vector<std::string> cells = ga::point_cells(e, space);
  if (ga::is_paper_space(space)) cells.erase(cells.begin() + 2);  // rho: runs.csv's alone
  std::string out;
  for (const std::string& cell : cells) out += "," + cell;
  return out;
}

void run_compare(const CompareOptions& o) {
  check_objective_flags(o.objective, o.common, *o.command);
  const bool program = o.objective.given();  // --objective-command: a program, not the simulator
  const fitness::Protocol protocol = resolve_protocol(o.common);
  const ga::OptimiserOptions options =
      optimiser_options(o.optimiser, protocol, program ? command_space(o.objective) : resolve_space(o.common));
  const std::vector<std::string> names = split_list_flag("--optimisers", o.optimisers);
  std::vector<ga::Optimiser> optimisers;
  for (const std::string& name : names) optimisers.push_back(ga::make_optimiser(name, options));
  check_int_flag("--repeats", o.repeats, 1, 100000);
  check_int_flag("--held-out-trials", o.held_out_trials, 1, 1'000'000, "per variant");
  check_int_flag("--checkpoints", o.checkpoints, 1, 1000);
  check_flag_at_least("--delta", o.delta, 0.0);
  check_flag_at_least("--region-theta", o.region_theta, 0.0);
  check_flag_at_least("--region-log10-rho", o.region_log_rho, 0.0);
  const long cost = program ? o.objective.trials : fitness::total_trials(protocol);
  check_int_flag("--budget", o.budget, cost, 1'000'000'000'000LL,
                 fmt::format("simulations; at least one evaluation = {}", cost));
  if (std::find(names.begin(), names.end(), "irace") != names.end() && o.budget < ga::kIraceMinExperiments)
    throw std::invalid_argument(
        fmt::format("--budget = {}: irace needs at least {} experiments (one simulation each) for two "
                    "parameters",
                    o.budget, ga::kIraceMinExperiments));
  std::optional<LandscapeBest> landscape;
  if (!o.landscape.empty()) landscape = read_landscape_best(o.landscape);
  // Refuse an --out that cannot be written now, or holds an earlier comparison, not after every
  // optimiser has run; the lock keeps a second compare out of it meanwhile.
  if (o.resume && o.replace) throw std::invalid_argument("--resume and --replace: give one of them");
  const std::unique_ptr<sim::FileLock> lock =
      o.resume ? claim_out_dir(o.out, {}, false, "compare")
               : claim_out_dir(o.out,
                               {"compare.json", "runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv",
                                "table.txt", "compare-settings.json", "journals"},
                               o.replace, "compare");
  // Every run's objective calls go into journals/OPTIMISER-rREPEAT.jsonl as they return, so that
  // a stopped comparison resumes (--resume, the same flags) by replaying them (ga/journal.h).
  const nlohmann::json settings = run_settings(o, protocol, options.ga.direction);
  // Every optimiser maximises: a minimised program reaches them (and the journals) negated, and
  // every training fitness written below is turned back into the program's value. The held-out
  // stage calls the program as it is, so its values (and the tables of them) are the user's.
  const ga::Direction direction = options.ga.direction;
  const bool minimize = direction == ga::Direction::minimize;
  const std::filesystem::path journals = std::filesystem::path(o.out) / "journals";
  if (o.resume) {
    const std::string record = (std::filesystem::path(o.out) / "compare-settings.json").string();
    if (!std::filesystem::exists(record))
      throw std::invalid_argument(
          fmt::format("--resume: {} holds no comparison to resume (no compare-settings.json)", o.out));
    check_resume_settings(o.out, record, settings);
  } else {
    if (o.replace) std::filesystem::remove_all(journals);
    sim::write_file_atomic((std::filesystem::path(o.out) / "compare-settings.json").string(), settings.dump(2) + "\n");
  }
  std::filesystem::create_directories(journals);

  const fitness::EvaluatorOptions base = evaluator_options(o.common);
  const sim::Engine engine = make_engine(o.common.engine);
  // The region around the paper's answer (1, 600) exists for the paper's space alone.
  const bool paper = ga::is_paper_space(options.ga);
  const auto in_region = [&](const ga::LogEntry& e) {
    return paper && std::abs(e.values.at(0) - kPaperTheta) <= o.region_theta &&
           std::abs(e.genes.at(1) - kPaperLogRho) <= o.region_log_rho;
  };
  std::vector<ga::Genotype> starts;
  std::vector<std::pair<double, double>> box;  // gene units, every parameter of the space
  for (const ga::Parameter& p : ga::parameters(options.ga)) box.emplace_back(p.gene_lo(), p.gene_hi());
  for (int r = 0; r < o.repeats; ++r) starts.push_back(ga::from_genes(ga::start_point(o.common.seed, r, box)));

  // ---- training runs, side by side --------------------------------------------------------
  std::vector<Job> jobs;
  for (int r = 0; r < o.repeats; ++r)
    for (const std::string& name : names) jobs.push_back({name, r, {}, 0.0});
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const unsigned workers = std::min<unsigned>(o.common.threads > 0 ? static_cast<unsigned>(o.common.threads) : hardware,
                                              static_cast<unsigned>(jobs.size()));
  std::cerr << fmt::format(
      "compare: {} optimisers × {} repeats, budget {} simulations ({} per "
      "evaluation), {} runs side by side; held-out {} trials per variant at "
      "{} checkpoints\n",
      names.size(), o.repeats, o.budget, cost, workers, o.held_out_trials, o.checkpoints);
  const auto started = std::chrono::steady_clock::now();
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished{0};
  std::vector<std::exception_ptr> errors(jobs.size());
  {
    std::vector<std::jthread> pool;
    for (unsigned w = 0; w < workers; ++w) {
      pool.emplace_back([&] {
        for (std::size_t k = next++; k < jobs.size(); k = next++) {
          Job& job = jobs[k];
          try {
            const ga::RepeatSeeds seeds = ga::repeat_seeds(o.common.seed, job.repeat);
            fitness::EvaluatorOptions eo = base;
            eo.seed = seeds.training;
            eo.threads = 1;
            fitness::Evaluator training(engine, protocol, eo);
            ga::OptimiseRequest request;
            request.budget = o.budget;
            request.simulations_per_evaluation = cost;
            request.seed = seeds.optimiser;
            request.start = starts[static_cast<std::size_t>(job.repeat)];
            // irace races over single training trials: the same trials, one at a time; over a
            // program's single runs, instance k the seed of run k of round 0.
            if (program) {
              request.per_instance =
                  ga::directed_instances(ga::command_instance_objective({o.objective.command, 1, o.objective.timeout, 1,
                                                                         seeds.training, sim::Stream::trial}),
                                         direction);
              request.instances = ga::kProgramInstances;
              request.invalid_fitness = ga::kWorstProgramFitness;
            } else {
              request.per_instance = ga::instance_objective(engine, protocol, seeds.training);
              request.instances = ga::irace_instances(protocol).size();
            }
            const std::size_t which =
                static_cast<std::size_t>(std::find(names.begin(), names.end(), job.optimiser) - names.begin());
            const std::string stem = (journals / fmt::format("{}-r{}", job.optimiser, job.repeat)).string();
            const auto journal_of = [&](const std::string& path) {
              return std::make_unique<ga::Journal>(path, o.resume && std::filesystem::exists(path));
            };
            const std::unique_ptr<ga::Journal> journal = journal_of(stem + ".jsonl");
            std::unique_ptr<ga::Journal> instance_journal;
            if (job.optimiser == "irace") {  // irace spends its budget through the per-instance objective
              instance_journal = journal_of(stem + ".instances.jsonl");
              const ga::Objective as_rounds = [live = request.per_instance](std::span<const fitness::Candidate> c,
                                                                            std::uint64_t instance) {
                return live(c, static_cast<std::size_t>(instance));
              };
              request.per_instance = [wrapped = instance_journal->wrap(as_rounds)](
                                         std::span<const fitness::Candidate> c, std::size_t instance) {
                return wrapped(c, instance);
              };
            }
            const auto t0 = std::chrono::steady_clock::now();
            const ga::Objective live = ga::directed(
                program ? program_objective(o.objective, seeds.training, 1, sim::Stream::trial, o.objective.trials)
                        : ga::evaluator_objective(training),
                direction);
            job.run = optimisers[which].run(journal->wrap(live), request);
            job.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const int done = ++finished;
            std::cerr << fmt::format("  [{}/{}] {} repeat {}: {} evaluations, {:.0f} s\n", done, jobs.size(),
                                     job.optimiser, job.repeat, job.run.log.size(), job.wall);
          } catch (...) {
            errors[k] = std::current_exception();
          }
        }
      });
    }
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  const double training_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  // ---- held-out re-evaluation of the best-so-far at the checkpoints -------------------------
  std::vector<long> checkpoints;
  for (int c = 1; c <= o.checkpoints; ++c)
    checkpoints.push_back(static_cast<long>(std::llround(static_cast<double>(o.budget) * c / o.checkpoints)));
  std::map<Key, std::size_t> point_index;
  std::vector<fitness::Candidate> points;
  // best[job][checkpoint]: the run's answer then (a log entry, or irace's elite) or none
  std::vector<std::vector<const ga::LogEntry*>> best(jobs.size());
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    for (long c : checkpoints) {
      const ga::LogEntry* b = ga::answer_at(jobs[k].run, c);
      best[k].push_back(b);
      if (!b) continue;
      const ga::LogEntry& e = *b;
      if (point_index.emplace(key_of(e), points.size()).second) points.push_back(ga::candidate_of(e, options.ga));
    }
  }
  fitness::Protocol held = protocol;
  fitness::override_trials(held, o.held_out_trials);
  fitness::Evaluator held_out(engine, held, base);
  const ga::Objective held_out_program = program ? program_objective(o.objective, o.common.seed, o.common.threads,
                                                                     sim::Stream::held_out, o.held_out_trials)
                                                 : ga::Objective();
  const long held_cost = program ? o.held_out_trials : fitness::total_trials(held);
  std::cerr << fmt::format(
      "re-evaluating {} distinct best-so-far points on {} held-out "
      "simulations each\n",
      points.size(), held_cost);
  const auto held_started = std::chrono::steady_clock::now();
  std::vector<double> held_fitness;
  std::vector<bool> held_valid;
  std::size_t invalid = 0;
  std::string first_invalid;
  constexpr std::size_t kChunk = 16;
  for (std::size_t first = 0; first < points.size(); first += kChunk) {
    const std::size_t last = std::min(points.size(), first + kChunk);
    const std::vector<fitness::Evaluation> scored =
        program ? held_out_program(std::span(points).subspan(first, last - first), 0)
                : held_out.evaluate(std::span(points).subspan(first, last - first), 0, sim::Stream::held_out);
    for (const fitness::Evaluation& e : scored) {
      held_fitness.push_back(e.overall.fitness);
      held_valid.push_back(e.valid);
      if (!e.valid && invalid++ == 0) first_invalid = e.error;
    }
    std::cerr << fmt::format("  {}/{} points\n", last, points.size());
  }
  // A point without a held-out fitness (an invalid evaluation, or no best-so-far yet at a
  // checkpoint) must rank with the worst. The simulator's fitness is a proportion, so that is 0; a
  // program's may be any number (negative included), so there it is the worst valid held-out
  // fitness of the comparison (the lowest; minimised, the highest): 0 would rank a failed point
  // above every valid one.
  std::optional<double> lowest;  // the worst, in the user's values
  for (std::size_t i = 0; i < held_fitness.size(); ++i)
    if (held_valid[i])
      lowest = minimize ? std::max(lowest.value_or(held_fitness[i]), held_fitness[i])
                        : std::min(lowest.value_or(held_fitness[i]), held_fitness[i]);
  const double floor_fitness = program ? lowest.value_or(0.0) : 0.0;
  for (std::size_t i = 0; i < held_fitness.size(); ++i)
    if (!held_valid[i]) held_fitness[i] = floor_fitness;
  // Say so, or a median of that number looks like a result.
  if (invalid > 0)
    std::cerr << fmt::format(
        "compare: warning: {} of {} held-out points are invalid evaluations, counted as fitness {:.6g}{} ({})\n",
        invalid, points.size(), floor_fitness,
        !program ? ""
        : lowest ? fmt::format(", the {} valid held-out fitness here, so that they rank with the worst",
                               minimize ? "highest" : "lowest")
                 : " (no held-out point is valid: the tables below rank nothing)",
        sim::one_line(first_invalid));
  const double held_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - held_started).count();

  // ---- tables -------------------------------------------------------------------------------
  const std::vector<ga::Parameter> space = ga::parameters(options.ga);
  std::string runs_csv = "optimiser,repeat";
  if (paper) {
    runs_csv += ",start_theta,start_log10_rho,checkpoint,simulations";
    for (const std::string& column : ga::point_columns(options.ga)) runs_csv += "," + column;
    runs_csv += ",training_fitness,held_out_fitness,in_region\n";
  } else {
    for (const ga::Parameter& p : space) runs_csv += ",start_" + p.name;
    runs_csv += ",checkpoint,simulations";
    for (const ga::Parameter& p : space) runs_csv += "," + p.name;
    runs_csv += ",training_fitness,held_out_fitness\n";
  }
  std::string log_csv =
      "optimiser,repeat,index,phase,round" + log_names(options.ga) + ",fitness,valid,simulations,cumulative\n";
  // value[optimiser][checkpoint][repeat]: held-out fitness of the best-so-far (the floor if none yet).
  std::vector<std::vector<std::vector<double>>> value(
      names.size(), std::vector<std::vector<double>>(
                        checkpoints.size(), std::vector<double>(static_cast<std::size_t>(o.repeats), floor_fitness)));
  std::vector<std::vector<double>> to_region(names.size());  // sims; ∞ when never reached
  std::vector<std::vector<bool>> final_region(names.size());
  // final_values[optimiser][parameter]: each repeat's final answer, value units (the paper's ρ
  // as its gene, log10 ρ)
  std::vector<std::vector<std::vector<double>>> final_values(names.size(),
                                                             std::vector<std::vector<double>>(space.size()));
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const Job& job = jobs[k];
    const std::size_t opt =
        static_cast<std::size_t>(std::find(names.begin(), names.end(), job.optimiser) - names.begin());
    const ga::Genotype& s = starts[static_cast<std::size_t>(job.repeat)];
    std::string start_cells;
    if (paper) {
      start_cells = fmt::format(",{},{}", s.genes.at(0), s.genes.at(1));
    } else {
      const std::vector<double> start_values = ga::values(s, options.ga);
      for (std::size_t i = 0; i < space.size(); ++i) start_cells += "," + ga::value_cell(space[i], start_values[i]);
    }
    for (std::size_t c = 0; c < checkpoints.size(); ++c) {
      if (!best[k][c]) continue;
      const ga::LogEntry& e = *best[k][c];
      const double h = held_fitness[point_index.at(key_of(e))];
      value[opt][c][static_cast<std::size_t>(job.repeat)] = h;
      std::string cells;
      for (const std::string& cell : ga::point_cells(e, options.ga)) cells += "," + cell;
      runs_csv +=
          fmt::format("{},{}{},{},{}{},{},{}{}\n", job.optimiser, job.repeat, start_cells, c + 1, checkpoints[c], cells,
                      ga::oriented(e.fitness, direction), h, paper ? (in_region(e) ? ",1" : ",0") : "");
      if (c + 1 == checkpoints.size()) {
        final_region[opt].push_back(in_region(e));
        for (std::size_t i = 0; i < space.size(); ++i)
          final_values[opt][i].push_back(paper && i == 1 ? e.genes.at(1) : e.values.at(i));
      }
    }
    // First simulation count at which the best-so-far (training) lies in the region; for
    // irace, its first elite there. (irace's log rows are single trials, round = the instance.)
    double reached = std::numeric_limits<double>::infinity();
    std::optional<std::size_t> b;
    for (std::size_t i = 0; i < job.run.log.size(); ++i) {
      const ga::LogEntry& e = job.run.log[i];
      log_csv += fmt::format("{},{},{},{},{}{},{},{},{},{}\n", job.optimiser, job.repeat, i, e.phase, e.round,
                             log_values(e, options.ga), ga::oriented(e.fitness, direction), e.valid ? 1 : 0,
                             e.simulations, e.cumulative);
      if (e.valid && (!b || e.fitness > job.run.log[*b].fitness)) b = i;
      if (job.run.answers.empty() && b && std::isinf(reached) && in_region(job.run.log[*b]))
        reached = static_cast<double>(e.cumulative);
    }
    for (const ga::LogEntry& a : job.run.answers)
      if (std::isinf(reached) && in_region(a)) reached = static_cast<double>(a.cumulative);
    to_region[opt].push_back(reached);
  }

  std::string curve_csv = "optimiser,simulations,median,q1,q3,runs\n";
  for (std::size_t opt = 0; opt < names.size(); ++opt)
    for (std::size_t c = 0; c < checkpoints.size(); ++c)
      curve_csv +=
          fmt::format("{},{},{},{},{},{}\n", names[opt], checkpoints[c], ga::quantile(value[opt][c], 0.5),
                      ga::quantile(value[opt][c], 0.25), ga::quantile(value[opt][c], 0.75), value[opt][c].size());

  const double threshold = landscape ? landscape->fitness - o.delta : std::numeric_limits<double>::quiet_NaN();
  // The paper's table has the region columns and the median answer in (θ, log10 ρ); a program's,
  // the median answer in each of its numeric parameters.
  std::string table_csv = "optimiser,runs,median,q1,q3,iqr,share_within_delta";
  std::string table_text = fmt::format("{:<18} {:>7} {:>15} {:>8}", "optimiser", "median", "IQR", "within δ");
  if (paper) {
    table_csv += ",share_in_region_final,reached_region,median_sims_to_region,median_theta,median_log10_rho\n";
    table_text += fmt::format(" {:>8} {:>8} {:>10} {:>7} {:>7}\n", "region", "reached", "sims→reg", "θ̃", "log ρ̃");
  } else {
    for (const ga::Parameter& p : space)
      if (p.type != ga::ParameterType::categorical) {
        table_csv += ",median_" + p.name;
        table_text += fmt::format(" {:>10}", "med " + p.name);
      }
    table_csv += "\n";
    table_text += "\n";
  }
  nlohmann::json table_json = nlohmann::json::array();
  const std::size_t last_c = checkpoints.size() - 1;
  for (std::size_t opt = 0; opt < names.size(); ++opt) {
    const std::vector<double>& v = value[opt][last_c];
    const double med = ga::quantile(v, 0.5), q1 = ga::quantile(v, 0.25), q3 = ga::quantile(v, 0.75);
    int within = 0;
    for (double x : v) within += landscape && x >= threshold ? 1 : 0;
    const double share = landscape ? static_cast<double>(within) / static_cast<double>(v.size())
                                   : std::numeric_limits<double>::quiet_NaN();
    table_csv += fmt::format("{},{},{},{},{},{},{}", names[opt], v.size(), med, q1, q3, q3 - q1, share);
    table_text += fmt::format("{:<18} {:>7.4f} [{:.4f},{:.4f}] {:>8}", names[opt], med, q1, q3,
                              landscape ? fmt::format("{}/{}", within, v.size()) : "-");
    nlohmann::json row = {{"optimiser", names[opt]},
                          {"median", med},
                          {"q1", q1},
                          {"q3", q3},
                          {"share_within_delta", landscape ? nlohmann::json(share) : nlohmann::json()}};
    if (paper) {
      int region = 0, reached = 0;
      for (bool in : final_region[opt]) region += in ? 1 : 0;
      for (double s : to_region[opt]) reached += std::isinf(s) ? 0 : 1;
      // Median over all runs with never = ∞: "∞" when more than half never got there.
      const double med_sims = ga::quantile(to_region[opt], 0.5);
      const double region_share = static_cast<double>(region) / static_cast<double>(o.repeats);
      const double mt = ga::quantile(final_values[opt][0], 0.5), mg = ga::quantile(final_values[opt][1], 0.5);
      table_csv += fmt::format(",{},{},{},{},{}\n", region_share, reached, med_sims, mt, mg);
      table_text += fmt::format(" {:>8} {:>8} {:>10} {:>7.3f} {:>7.3f}\n", fmt::format("{}/{}", region, o.repeats),
                                fmt::format("{}/{}", reached, o.repeats),
                                std::isinf(med_sims) ? std::string("never") : fmt::format("{:.0f}", med_sims), mt, mg);
      row["share_in_region_final"] = region_share;
      row["reached_region"] = reached;
      row["median_sims_to_region"] = std::isinf(med_sims) ? nlohmann::json("never") : nlohmann::json(med_sims);
    } else {
      for (std::size_t i = 0; i < space.size(); ++i) {
        if (space[i].type == ga::ParameterType::categorical) continue;
        const double m = ga::quantile(final_values[opt][i], 0.5);
        table_csv += fmt::format(",{}", m);
        table_text += fmt::format(" {:>10.4g}", m);
        row["median_" + space[i].name] = m;
      }
      table_csv += "\n";
      table_text += "\n";
    }
    table_json.push_back(std::move(row));
  }

  // Paired tests on the final held-out best-so-far, every pair, Holm-corrected together.
  struct Test {
    std::size_t a, b;
    ga::Wilcoxon w;
    double median_difference;
  };
  std::vector<Test> tests;
  std::vector<double> ps;
  for (std::size_t a = 0; a < names.size(); ++a)
    for (std::size_t b = a + 1; b < names.size(); ++b) {
      std::vector<double> diff;
      for (int r = 0; r < o.repeats; ++r)
        diff.push_back(value[a][last_c][static_cast<std::size_t>(r)] - value[b][last_c][static_cast<std::size_t>(r)]);
      tests.push_back({a, b, ga::wilcoxon_signed_rank(value[a][last_c], value[b][last_c]), ga::quantile(diff, 0.5)});
      ps.push_back(tests.back().w.p);
    }
  const std::vector<double> adjusted = ga::holm(ps);
  std::string tests_csv = "optimiser_a,optimiser_b,median_difference,n,zeros,w_plus,w_minus,w,p,p_holm,method\n";
  std::string tests_text =
      fmt::format("{:<18} {:<18} {:>9} {:>3} {:>6} {:>8} {:>8}\n", "a", "b", "med(a−b)", "n", "W", "p", "p_holm");
  for (std::size_t t = 0; t < tests.size(); ++t) {
    const Test& x = tests[t];
    tests_csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", names[x.a], names[x.b], x.median_difference, x.w.n,
                             x.w.zeros, x.w.w_plus, x.w.w_minus, x.w.w, x.w.p, adjusted[t], x.w.method);
    tests_text += fmt::format("{:<18} {:<18} {:>9.4f} {:>3} {:>6.1f} {:>8.4f} {:>8.4f}\n", names[x.a], names[x.b],
                              x.median_difference, x.w.n, x.w.w, x.w.p, adjusted[t]);
  }

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  long training_sims = 0;
  for (const Job& j : jobs) training_sims += j.run.simulations;
  nlohmann::json summary = {{"optimisers", names},
                            {"budget", o.budget},
                            {"repeats", o.repeats},
                            {"simulations_per_evaluation", cost},
                            {"held_out_trials_per_variant", o.held_out_trials},
                            {"checkpoints", checkpoints},
                            {"seed", o.common.seed},
                            {"engine", program ? std::string("program") : o.common.engine},
                            {"threads", workers},
                            {"noise", ga::to_string(options.rounds)},
                            {"restart", options.restart},
                            {"ga_population", options.ga.population},
                            {"ga_fraction", options.ga_fraction},
                            {"delta", o.delta},
                            {"training_simulations", training_sims},
                            {"held_out_simulations", static_cast<long>(points.size()) * held_cost},
                            {"wall_s", wall},
                            {"training_wall_s", training_wall},
                            {"held_out_wall_s", held_wall},
                            {"table", table_json}};
  if (paper)
    summary["region"] = {{"theta", kPaperTheta},
                         {"log10_rho", kPaperLogRho},
                         {"half_width_theta", o.region_theta},
                         {"half_width_log10_rho", o.region_log_rho}};
  else summary["parameters"] = ga::parameter_names(options.ga);
  // Which way "best" was meant (the medians are the program's values; lower is better); absent:
  // maximize, as in every compare.json before it.
  if (minimize) summary["direction"] = ga::to_string(direction);
  if (landscape)
    summary["landscape"] = {{"file", o.landscape},
                            {"best_fitness", landscape->fitness},
                            {"best_theta", landscape->theta},
                            {"best_log10_rho", landscape->log10_rho}};
  std::cout << fmt::format("final held-out best-so-far at {} simulations ({} runs each){}{}:\n", o.budget, o.repeats,
                           minimize ? ", minimised (lower is better)" : "",
                           landscape ? fmt::format("; within δ = fitness ≥ {:.4f} (landscape best "
                                                   "{:.4f} − {})",
                                                   threshold, landscape->fitness, o.delta)
                                     : "")
            << table_text << "\npaired Wilcoxon signed-rank tests, Holm-corrected:\n"
            << tests_text
            << fmt::format("\n{} training + {} held-out simulations in {:.0f} s; {}/\n", training_sims,
                           static_cast<long>(points.size()) * held_cost, wall, o.out);
  std::cout << std::flush;  // the answer is on screen before anything can fail writing it
  sim::write_file_atomic(o.out + "/runs.csv", runs_csv);
  sim::write_file_atomic(o.out + "/evaluations.csv", log_csv);
  sim::write_file_atomic(o.out + "/curve.csv", curve_csv);
  sim::write_file_atomic(o.out + "/table.csv", table_csv);
  sim::write_file_atomic(o.out + "/tests.csv", tests_csv);
  sim::write_file_atomic(o.out + "/compare.json", summary.dump(2) + "\n");
  sim::write_file_atomic(o.out + "/table.txt", table_text + "\n" + tests_text);
}

}  // namespace

void add_compare(CLI::App& app) {
  auto options = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand("compare",
                                     "optimisers side by side under one budget of simulations, repeated, with "
                                     "held-out re-evaluation and paired tests");
  add_protocol_flags(*cmd, options->common);
  add_optimiser_flags(*cmd, options->optimiser);
  cmd->add_option("--optimisers", options->optimisers,
                  "comma-separated names (ga, LN_SBPLX, "
                  "cmaes, xnes, irace, ga+LN_BOBYQA, ...); irace runs R's irace (Rscript) with "
                  "maxExperiments = --budget, one simulation per experiment, and answers its "
                  "elite after each finished iteration");
  cmd->add_option("--budget", options->budget, "training simulations per run")->required();
  cmd->add_option("--repeats", options->repeats, "runs per optimiser (default 10)");
  cmd->add_option("--held-out-trials", options->held_out_trials,
                  "held-out trials per variant for each best-so-far (default 50)");
  cmd->add_option("--checkpoints", options->checkpoints,
                  "budget checkpoints for the held-out re-evaluation (default 4: 25/50/75/100%)");
  cmd->add_option("--landscape", options->landscape, "landscape CSV whose best defines 'within δ'");
  cmd->add_option("--delta", options->delta, "δ in fitness units (default 0.05)");
  cmd->add_option("--region-theta", options->region_theta,
                  "half-width in theta of the region around the paper's (1, 600) (default 0.15)");
  cmd->add_option("--region-log10-rho,--region-log-rho", options->region_log_rho,
                  "half-width in log10 rho of that region (default 0.5)");
  cmd->add_option("--out", options->out, "directory for the CSVs, compare.json and table.txt")->required();
  cmd->add_flag("--replace", options->replace,
                "overwrite the results of an earlier comparison in --out (refused without it)");
  cmd->add_flag("--resume", options->resume,
                "continue the stopped comparison in --out (the same flags again): each run's journal in "
                "--out/journals is replayed, then it goes on; the held-out stage is run again");
  add_objective_flags(*cmd, options->objective);
  options->command = cmd;
  cmd->callback([options] { run_compare(*options); });
}

}  // namespace swarmtune::cli
