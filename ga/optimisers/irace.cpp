// irace (R's iterated racing, Debian's r-cran-irace 3.5) behind the optimiser interface
// (ga/optimiser.h), as "irace" (experiments/irace/README.md).
//
// How it runs: a temporary folder gets parameters.txt (θ and log10 ρ over the GA's gene box),
// instances.txt (0 .. n−1: the request's per-instance objective, one training trial each, the
// order of ga/irace.h's irace_instances) and driver.R; then `RSCRIPT --vanilla driver.R DIR
// BUDGET SEED FIRST_TEST` is started with an argv (posix_spawnp, no shell). driver.R calls
// irace::irace() with a targetRunnerParallel function: each batch of experiments irace wants
// run is written to fd 3 (a pipe to us) as
//     E COUNT
//     CONFIG_ID INSTANCE THETA LOG10_RHO        (COUNT lines, %.17g)
// and the costs, one line each, are read back from its stdin (a socketpair, so that our writes
// never raise SIGPIPE if R dies). irace's own output goes to DIR/irace.log, whose tail is the
// error message when R fails. When irace is done, driver.R loads irace.Rdata and writes
//     ITER I EXPERIMENTS ELITE_ID               (per iteration: experiments spent by its end)
//     FINAL ELITE_ID
//     END
//
// Budget: one experiment = one simulation, counted by the Ledger (declared cost 1), and
// maxExperiments = the budget, so irace can never spend more; an experiment the Ledger refused
// would be a bug and ends the run with an error. Below kIraceMinExperiments (irace's own minimum
// for two real parameters) the request is refused before R starts.
//
// Cost: −fitness of that one trial (−request.invalid_fitness when the simulation was invalid: 0,
// the worst of the paper's fitness, as swarmtune irace-runner prints it; for a program, 1e300);
// deterministic = 1, since an instance is a fixed trial (a fixed seed of a program's run).
//
// Answers: irace's answer is its elite, not its best single-trial experiment, so the run gives
// run.answers: after iteration i, the elite irace names for it (iterationElites[i]), at the
// simulations spent by the end of that iteration (experimentLog rows with iteration ≤ i), with
// fitness = the mean trial fitness of that elite over its experiments so far (what irace ranks
// it by) and `simulations` = how many experiments that mean is over. Before the first
// iteration ends there is no answer. The last answer is irace's final elite.
//
// Determinism: irace's seed is derived from the request's seed; costs are deterministic; R runs
// with --vanilla (no profile); the batches are evaluated here in the order given, so irace's
// own `parallel` setting (ignored with targetRunnerParallel) plays no part.

#include <sys/types.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "ga/irace.h"
#include "ga/optimisers/driver.h"
#include "ga/optimisers/family.h"
#include "sim/rng.h"

namespace swarmtune::ga {
namespace {

constexpr long kMaxExperiments = 2'147'483'647;       // R's .Machine$integer.max
constexpr std::string_view kWho = "irace: driver.R";  // in messages about what it sent

constexpr std::string_view kDriver =
    R"R(# swarmtune's irace driver (ga/optimisers/irace.cpp wrote it; it runs in a temporary folder).
# Arguments: DIR MAX_EXPERIMENTS SEED FIRST_TEST. Batches of experiments go to swarmtune on fd 3,
# their costs come back on stdin.
args <- commandArgs(trailingOnly = TRUE)
dir <- args[1]
suppressPackageStartupMessages(library(irace))
to_parent <- file("/dev/fd/3", open = "w", raw = TRUE)
from_parent <- file("stdin", open = "r")
send <- function(lines) {
  writeLines(lines, to_parent)
  flush(to_parent)
}
genes <- readLines(file.path(dir, "genes.txt"))
runner <- function(experiments, exec.target.runner, scenario, target.runner) {
  send(c(sprintf("E %d", length(experiments)),
         vapply(experiments, function(e)
           paste(sprintf("%d %s", as.integer(e$id.configuration), e$instance),
                 paste(sprintf("%.17g", vapply(genes, function(g) as.numeric(e$configuration[[g]]), 0)),
                       collapse = " ")), "")))
  costs <- readLines(from_parent, n = length(experiments))
  if (length(costs) != length(experiments))
    stop("swarmtune sent ", length(costs), " costs for ", length(experiments), " experiments")
  lapply(as.numeric(costs), function(cost) list(cost = cost, time = NA))
}
parameters <- readParameters(file = file.path(dir, "parameters.txt"))
scenario <- list(targetRunnerParallel = runner,
                 instances = readLines(file.path(dir, "instances.txt")),
                 maxExperiments = as.integer(args[2]), seed = as.integer(args[3]),
                 firstTest = as.integer(args[4]), deterministic = 1, execDir = dir,
                 logFile = file.path(dir, "irace.Rdata"), quiet = TRUE)
scenario <- checkScenario(defaultScenario(scenario))
elites <- irace(scenario, parameters)
load(file.path(dir, "irace.Rdata"))
used <- iraceResults$experimentLog[, "iteration"]
its <- iraceResults$iterationElites
for (i in seq_along(its)) send(sprintf("ITER %d %d %d", i, sum(used <= i), as.integer(its[i])))
send(sprintf("FINAL %d", as.integer(elites$.ID.[1])))
send("END")
)R";

struct Iteration {
  long experiments = 0;
  long elite = 0;
};

void irace_phase(const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run, const OptimiseRequest& request) {
  if (!request.per_instance || request.instances == 0)
    throw std::invalid_argument(
        "irace: this command gives it no per-instance objective (irace "
        "races over single training trials); run it with swarmtune "
        "compare --optimisers irace");
  if (request.budget < kIraceMinExperiments)
    throw std::invalid_argument(
        fmt::format("irace: budget = {} simulations is below irace's minimum of {} experiments (one "
                    "simulation each) for two real parameters",
                    request.budget, kIraceMinExperiments));
  if (request.budget > kMaxExperiments)
    throw std::invalid_argument(
        fmt::format("irace: budget = {} simulations is above {}, the most R's integers (irace's "
                    "maxExperiments) hold",
                    request.budget, kMaxExperiments));
  // Every gene of the space in gene units (θ, log10 ρ, then each declared parameter's gene:
  // log10 of its value under a log scale), as real parameters; integers are rounded where a
  // gene becomes a setting (ga/space.h), so irace may propose equal settings twice.
  const GaConfig& space = options.ga;
  driver::TempDir dir("irace");
  driver::write_text("irace", dir.path() / "driver.R", kDriver);
  std::string parameters, gene_names;
  const std::vector<Parameter> genes = ga::parameters(space);
  for (std::size_t i = 0; i < genes.size(); ++i) {
    // The paper's ρ gene is log10 ρ, named so (irace's parameters are genes, not values).
    const std::string name = is_paper_space(space) && i == 1 ? "log10_rho" : genes[i].name;
    parameters += fmt::format("{} \"\" r ({}, {})\n", name, genes[i].gene_lo(), genes[i].gene_hi());
    gene_names += name + "\n";
  }
  const std::size_t dims = genes.size();
  driver::write_text("irace", dir.path() / "parameters.txt", parameters);
  driver::write_text("irace", dir.path() / "genes.txt", gene_names);
  std::string instances;
  for (std::size_t k = 0; k < request.instances; ++k) instances += fmt::format("{}\n", k);
  driver::write_text("irace", dir.path() / "instances.txt", instances);

  // R's set.seed takes a 32-bit integer; irace wants it positive.
  const std::uint64_t derived = sim::derive_seed(request.seed, {sim::stream_id(sim::Stream::optimiser), 7});
  const long irace_seed = static_cast<long>(derived % 2'147'483'646ULL) + 1;
  // A deterministic race cannot start on more instances than there are (irace's firstTest, 5).
  const std::size_t first_test = std::min<std::size_t>(5, request.instances);
  const std::string dir_text = dir.path().string();
  const std::vector<std::string> argv_text = {options.rscript,
                                              "--vanilla",
                                              (dir.path() / "driver.R").string(),
                                              dir_text,
                                              fmt::format("{}", request.budget),
                                              fmt::format("{}", irace_seed),
                                              fmt::format("{}", first_test)};
  const std::string log_path = (dir.path() / "irace.log").string();
  driver::Spawned spawned =
      driver::spawn("irace", argv_text, log_path, "irace needs R: Debian's r-base-core and r-cran-irace");
  const std::string& command = spawned.command;
  driver::Child& child = spawned.child;
  driver::Fd& ours_out = spawned.to_child;
  driver::Fd& ours_in = spawned.from_child;

  // configuration ID → its point and its experiments (log indices)
  struct Configuration {
    Genotype genotype;
    std::vector<std::size_t> experiments;
  };
  std::map<long, Configuration> configurations;
  std::vector<Iteration> iterations;
  long final_elite = -1;
  bool ended = false;
  driver::LineReader reader(ours_in.get());
  std::string line;
  std::vector<fitness::Candidate> batch;
  std::vector<std::size_t> batch_instance;
  std::vector<long> batch_configuration;
  while (reader.next(line)) {
    const std::vector<std::string_view> w = driver::words(line);
    if (w.size() == 2 && w[0] == "E") {
      const auto count = driver::to_size(w[1], line, kWho);
      batch.clear();
      batch_instance.clear();
      batch_configuration.clear();
      for (std::size_t i = 0; i < count; ++i) {
        if (!reader.next(line)) break;
        const std::vector<std::string_view> x = driver::words(line);
        if (x.size() != 2 + dims)
          throw std::runtime_error(fmt::format("irace: driver.R sent an unreadable line '{}'", line));
        const auto id = driver::to_long(x[0], line, kWho);
        const auto instance = driver::to_size(x[1], line, kWho);
        if (instance >= request.instances)
          throw std::runtime_error(
              fmt::format("irace: driver.R asked for instance {} of {}", instance, request.instances));
        std::vector<double> point;
        for (std::size_t d = 0; d < dims; ++d) point.push_back(driver::to_double(x[2 + d], line, kWho));
        const Genotype g = clip(from_genes(point), space);
        configurations[id].genotype = g;
        batch.push_back(decode(g, space));
        batch_instance.push_back(instance);
        batch_configuration.push_back(id);
      }
      if (batch.size() != count) break;  // R died mid-batch: its status says why
      // One Ledger call per instance, in the batch's order of first appearance.
      std::vector<double> costs(count, 0.0);
      std::vector<bool> done(count, false);
      for (std::size_t i = 0; i < count; ++i) {
        if (done[i]) continue;
        std::vector<std::size_t> members;
        for (std::size_t j = i; j < count; ++j)
          if (!done[j] && batch_instance[j] == batch_instance[i]) members.push_back(j);
        std::vector<fitness::Candidate> group;
        for (std::size_t j : members) group.push_back(batch[j]);
        const std::size_t instance = batch_instance[i];
        const std::size_t first_entry = run.log.size();
        try {
          ledger.evaluate(group, instance, "irace");
        } catch (const BudgetExhausted&) {
          throw std::logic_error(fmt::format("irace asked for more than its maxExperiments = {} ({} spent)",
                                             request.budget, run.simulations));
        }
        for (std::size_t m = 0; m < members.size(); ++m) {
          const std::size_t j = members[m];
          const LogEntry& e = run.log[first_entry + m];
          costs[j] = 0.0 - (e.valid ? e.fitness : request.invalid_fitness);  // 0 for fitness 0, not −0
          configurations[batch_configuration[j]].experiments.push_back(first_entry + m);
          done[j] = true;
        }
      }
      std::string reply;
      for (double c : costs) reply += fmt::format("{}\n", c);
      driver::send_all("irace", ours_out.get(), reply);
    } else if (w.size() == 4 && w[0] == "ITER") {
      iterations.push_back({driver::to_long(w[2], line, kWho), driver::to_long(w[3], line, kWho)});
    } else if (w.size() == 2 && w[0] == "FINAL") {
      final_elite = driver::to_long(w[1], line, kWho);
    } else if (w.size() == 1 && w[0] == "END") {
      ended = true;
    } else {
      throw std::runtime_error(fmt::format("irace: driver.R sent an unreadable line '{}'", line));
    }
  }
  ours_out.reset();
  const int status = child.wait();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !ended) {
    const std::string how = driver::how_it_ended(status);
    std::string why = driver::tail(log_path, 4);
    if (why.find("no package called") != std::string::npos) why += " (install R's irace: Debian's r-cran-irace)";
    throw std::runtime_error(fmt::format("irace: '{}' {}{}: {}", command, how, ended ? "" : " before finishing", why));
  }
  if (iterations.empty() || !configurations.contains(final_elite))
    throw std::runtime_error(fmt::format("irace: '{}' named no elite ({} iterations)", command, iterations.size()));
  if (iterations.back().experiments != static_cast<long>(run.log.size()))
    throw std::runtime_error(fmt::format("irace: its log counts {} experiments, swarmtune ran {}",
                                         iterations.back().experiments, run.log.size()));

  for (std::size_t i = 0; i < iterations.size(); ++i) {
    const Iteration& it = iterations[i];
    const long elite = i + 1 == iterations.size() ? final_elite : it.elite;
    const auto c = configurations.find(elite);
    if (c == configurations.end() || it.experiments <= 0)
      throw std::runtime_error(fmt::format("irace: iteration {} names configuration {}, never run", i + 1, elite));
    double sum = 0.0;
    long count = 0;
    for (std::size_t k : c->second.experiments)
      if (static_cast<long>(k) < it.experiments) {
        const LogEntry& e = run.log[k];
        sum += e.valid ? e.fitness : request.invalid_fitness;  // what irace saw for an invalid one
        ++count;
      }
    LogEntry answer;
    answer.phase = "irace elite";
    answer.round = i + 1;  // the iteration
    answer.genes = c->second.genotype.genes;
    answer.values = point_values(decode(c->second.genotype, space), space);
    answer.fitness = count > 0 ? sum / static_cast<double>(count) : 0.0;
    answer.valid = count > 0;
    answer.simulations = count;
    answer.cumulative = run.log[static_cast<std::size_t>(it.experiments) - 1].cumulative;
    run.answers.push_back(answer);
  }
  const LogEntry& answer = run.answers.back();
  run.stops.push_back(
      fmt::format("irace: {} iterations, {} experiments, elite {} ({})", iterations.size(), run.log.size(), final_elite,
                  is_paper_space(space) ? fmt::format("θ = {}, log10 ρ = {}", answer.values.at(0), answer.genes.at(1))
                                        : point_text(decode(genotype_of(answer), space), space)));
}

}  // namespace

OptimiserFamily irace_family() {
  return {"irace", [] { return std::vector<std::string>{"irace"}; },
          [](std::string_view, const OptimiserOptions& options) {
            return Optimiser{"irace", [options](const Objective&, const OptimiseRequest& request) {
                               // The Ledger counts single trials: declared cost 1 per experiment.
                               OptimiseRequest per_trial = request;
                               per_trial.simulations_per_evaluation = 1;
                               const Objective by_instance = [&request](std::span<const fitness::Candidate> candidates,
                                                                        std::uint64_t instance) {
                                 return request.per_instance(candidates, static_cast<std::size_t>(instance));
                               };
                               OptimiserRun run;
                               Ledger ledger(by_instance, per_trial, run, options.ga);
                               irace_phase(options, ledger, run, per_trial);
                               return run;
                             }};
          }};
}

}  // namespace swarmtune::ga
