#pragma once
// One optimiser interface for the GA, every NLopt algorithm, pagmo2's CMA-ES and xNES and
// "GA then NLopt". Each family lives in a file of its own in ga/optimisers/
// (family.h says how to add one).
//
// An optimiser is a value: a name and one function run(objective, request) → OptimiserRun
// (one small interface, no class tree). Every optimiser searches the genotype box of the
// problem's space (ga/space.h: for the paper (θ, log10 ρ), for a program its own parameters) and
// is given
//   - a budget counted in SIMULATIONS, not evaluations, and the declared cost of one evaluation
//     (`simulations_per_evaluation`, an upper bound: the protocol's total trials). The budget is
//     enforced by counting in one place, the Ledger below: an evaluation is refused (the
//     optimiser stops) when the simulations used plus its declared cost would exceed the budget,
//     so the budget is never exceeded whatever the algorithm does;
//   (every optimiser searches every gene of the space, in gene units)
//   - a seed, from which all of the optimiser's own randomness derives (GA breeding, NLopt's
//     stochastic algorithms, restart points), so the same request repeats the same log.
// Every evaluation is logged: the point (its genes and its values), its training fitness, the
// simulations it used and the cumulative simulations after it.
//
// The objective must be deterministic in (candidates, round) (ga/objective.h). Which rounds an
// optimiser passes decides its noise: the GA passes its generation (fresh trials each
// generation, common to the whole population); NLopt passes one fixed round by default (common
// random numbers: a deterministic sample-average surface on which simplex and trust-region
// logic stays meaningful) or a fresh round per call (RoundPolicy::fresh).

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fitness/evaluator.h"
#include "ga/config.h"
#include "ga/genotype.h"
#include "ga/objective.h"

namespace swarmtune::ga {

enum class RoundPolicy {
  fixed,  // every NLopt call on round `round_base`: common random numbers across calls
  fresh,  // call k on round `round_base + k`: noise sampled anew each call
};
std::string_view to_string(RoundPolicy policy);
RoundPolicy parse_round_policy(std::string_view text, std::string_view field);  // "crn" | "fresh"

struct OptimiserOptions {
  GaConfig ga;  // the GA's configuration (population, breeding, bounds)
  // NLopt: initial steps in gene units (θ, decades of ρ), and the noise policy.
  double step_theta = 0.2;
  double step_log_rho = 2.0;
  RoundPolicy rounds = RoundPolicy::fixed;
  // NLopt: the x-resolution (absolute, gene units) below which a local algorithm stops — and,
  // with `restart`, starts again elsewhere. Noise cannot trip it (it is about steps, not
  // values); without it a trust-region or simplex method on the piecewise-constant surface of
  // a finite trial set shrinks onto one plateau and spends the rest of the budget there (seen:
  // BOBYQA evaluating one point to 1e-9 for 24 of its 40 evaluations). f-tolerances stay 0.
  double xtol_theta = 1e-3;
  double xtol_log_rho = 1e-2;
  // NLopt: when an algorithm stops before the budget is spent (converged, roundoff, its own
  // limit), restart it from a uniform random point drawn from the seed, until the budget is
  // spent. Without restarts the rest of the budget is left unused.
  bool restart = true;
  // pagmo2's cmaes and xnes: λ, the population per generation (0: 4 + ⌊3 ln n⌋, at least 5),
  // and the initial step as a fraction of each gene's range (the search runs on the unit box).
  int es_population = 0;
  double es_sigma0 = 0.3;
  // "ga+NAME": the GA's share of the budget; NAME then refines the GA's best-so-far.
  double ga_fraction = 0.5;
  // The GA evaluates equal genotypes of one generation once (needs common random numbers).
  bool deduplicate = true;
  // irace: the R interpreter it runs in (a name looked up on PATH, or a path).
  std::string rscript = "Rscript";
  // optuna-tpe, optuna-cmaes: the Python that has Optuna (Debian's python3-optuna is for
  // /usr/bin/python3, which a virtual environment's python3 on PATH may not see).
  std::string python = "/usr/bin/python3";
};

// Throws std::invalid_argument naming the field.
void validate(const OptimiserOptions& options);

struct OptimiseRequest {
  long budget = 0;                      // simulations, > 0
  long simulations_per_evaluation = 1;  // declared cost (upper bound) of one candidate, > 0
  std::uint64_t seed = 1;
  std::optional<Genotype> start;  // local NLopt algorithms start here; default: centre
  std::uint64_t round_base = 0;   // first round the optimiser uses
  // For an optimiser that races over single trials (irace): one simulation per candidate on
  // instance k in [0, instances). Empty for the others; irace refuses a request without it.
  InstanceObjective per_instance;
  std::size_t instances = 0;
  // What an invalid evaluation counts as where an optimiser must give it a number (irace's cost is
  // −this): 0 for the paper's fitness, which lies in [0, 1]; a program's fitness has no floor, so
  // compare --objective-command gives kWorstProgramFitness.
  double invalid_fitness = 0.0;
};
inline constexpr double kWorstProgramFitness = -1e300;

struct LogEntry {
  std::string phase;  // "ga" or the NLopt algorithm's name
  std::uint64_t round = 0;
  std::vector<double> genes{};   // the point in gene units, the space's order (the paper: θ, log10 ρ, ...)
  std::vector<double> values{};  // the parameters' values, the same order (the paper: θ, ρ, ...)
  double fitness = 0.0;          // training fitness; NaN when invalid
  bool valid = true;
  long simulations = 0;  // this evaluation (0 for a GA duplicate)
  long cumulative = 0;   // all simulations so far, this one included
};

struct OptimiserRun {
  std::vector<LogEntry> log;        // every evaluation, in order
  long simulations = 0;             // = log.back().cumulative; never above the budget
  std::optional<std::size_t> best;  // index of the best valid entry (first of equals)
  std::vector<std::string> stops;   // why each phase / restart ended, for the record
  // The optimiser's own answer as the run went, for one whose answer is not its best logged
  // evaluation (irace: a log entry is one trial, its answer the elite of the last finished
  // iteration). Each entry's `cumulative` is the simulations spent when it became the answer;
  // empty for the others. answer_at() reads it.
  std::vector<LogEntry> answers;
};

struct Optimiser {
  std::string name;
  std::function<OptimiserRun(const Objective&, const OptimiseRequest&)> run;
};

// "ga", the NLopt names (LN_SBPLX, ...), the pagmo2 names (cmaes, xnes), "irace", "optuna-tpe",
// "optuna-cmaes" and "ga+NAME"
// for each NLopt name: every family's in ga/optimisers/. An unknown name throws std::invalid_argument
// listing every valid one.
Optimiser make_optimiser(std::string_view name, const OptimiserOptions& options = {});
std::vector<std::string> optimiser_names();

// An entry's point in gene space.
Genotype genotype_of(const LogEntry& entry);
// The candidate an entry evaluated (ga/space.h's decode of its genes).
fitness::Candidate candidate_of(const LogEntry& entry, const GaConfig& config);
// The values of a candidate in the space's order: the paper's θ, ρ, then each declared setting by
// name; a program's parameters by name.
std::vector<double> point_values(const fitness::Candidate& candidate, const GaConfig& config);

// How files show a logged point, one column per entry of point_columns: for the paper problem
// theta,log10_rho,rho then each declared setting's value (the columns the paper's files always
// had); for a program each parameter's value by its name (a categorical's choice as text).
std::vector<std::string> point_columns(const GaConfig& config);
std::vector<std::string> point_cells(const LogEntry& entry, const GaConfig& config);
// One value's cell: a categorical's choice as text, else the shortest round-trip number.
std::string value_cell(const Parameter& parameter, double value);

// The best valid entry among the first `count` entries of `log` (first of equals), if any.
std::optional<std::size_t> best_in_prefix(std::span<const LogEntry> log, std::size_t count);
// The best valid entry among those with cumulative ≤ simulations (best-so-far at a checkpoint).
std::optional<std::size_t> best_at(std::span<const LogEntry> log, long simulations);

// What a run answers after `simulations`: the last of run.answers given by then when the
// optimiser gives its own answers, else the best valid log entry by then (best_at); nullptr when
// there is none yet.
const LogEntry* answer_at(const OptimiserRun& run, long simulations);

// The one place budgets are counted. Wraps an objective; evaluate() logs every evaluation and
// throws BudgetExhausted, evaluating nothing, when the batch's declared cost would exceed the
// budget. An objective that reports more simulations than declared is a logic error (the
// budget could no longer be guaranteed) and throws std::logic_error.
struct BudgetExhausted {};
// An objective whose first kFailFastEvaluations evaluations all fail is broken (a program that
// always exits non-zero): Ledger::evaluate throws std::runtime_error with the first reason then,
// instead of spending the rest of the budget on it.
inline constexpr std::size_t kFailFastEvaluations = 10;

class Ledger {
 public:
  // `space`: the problem's space, for the log's genes and values (must outlive the ledger).
  Ledger(const Objective& objective, const OptimiseRequest& request, OptimiserRun& run, const GaConfig& space);

  long remaining() const { return limit_ - run_.simulations; }
  // How many more candidates fit in the budget at the declared cost.
  long affordable() const { return remaining() / cost_; }
  std::vector<fitness::Evaluation> evaluate(std::span<const fitness::Candidate> candidates, std::uint64_t round,
                                            std::string_view phase);
  // Lowers (or restores) the simulations this phase may reach, never above the budget: the GA
  // phase of "ga+NAME" stops at its share.
  void limit(long simulations);
  // The wrapped objective with the budget check in front, for evaluate_population().
  Objective checked(std::string_view phase);

 private:
  const Objective& objective_;
  long budget_;
  long limit_;
  long cost_;
  OptimiserRun& run_;
  const GaConfig& space_;
  std::string first_error_;  // why the first invalid evaluation was
};

}  // namespace swarmtune::ga
