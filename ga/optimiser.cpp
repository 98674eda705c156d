#include "ga/optimiser.h"

#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "ga/generational.h"
#include "ga/nlopt_optimiser.h"
#include "sim/rng.h"

namespace swarmtune::ga {
namespace {

constexpr std::string_view kChainPrefix = "ga+";

// The GA until the ledger's limit. The GA needs a whole evaluated generation to breed the next,
// so the last generation that does not fit is TRUNCATED: its first affordable distinct
// genotypes (population order: the elites first, then children) are evaluated and logged, and
// the run ends there — the budget is used to the last evaluation that fits. Returns the rounds
// used (generations begun).
std::uint64_t ga_phase(const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run,
                       std::uint64_t seed, std::uint64_t round_base) {
  const GaConfig& config = options.ga;
  GaState state = start(config, seed);
  const Objective checked = ledger.checked("ga");
  for (;;) {
    const std::uint64_t round = round_base + state.generation;
    const std::vector<fitness::Candidate> candidates = ask(config, state);
    std::vector<fitness::Candidate> distinct;
    if (options.deduplicate) {
      std::map<std::pair<std::uint64_t, std::uint64_t>, bool> seen;
      for (const fitness::Candidate& c : candidates)
        if (seen.emplace(std::pair{std::bit_cast<std::uint64_t>(c.theta),
                                   std::bit_cast<std::uint64_t>(c.rho)}, true).second)
          distinct.push_back(c);
    } else {
      distinct = candidates;
    }
    const long affordable = ledger.affordable();
    if (static_cast<long>(distinct.size()) > affordable) {
      if (affordable > 0) {
        distinct.resize(static_cast<std::size_t>(affordable));
        ledger.evaluate(distinct, round, "ga");
      }
      run.stops.push_back(fmt::format(
          "ga: budget spent; generation {} truncated to {} of {} distinct genotypes",
          state.generation, affordable > 0 ? affordable : 0, candidates.size()));
      return state.generation + 1;
    }
    const std::vector<fitness::Evaluation> evaluations =
        evaluate_population(checked, candidates, round, options.deduplicate);
    const GenerationStats stats = summarise(state, evaluations);
    tell(config, seed, state, stats);
  }
}

Genotype centre(const GeneBounds& b) {
  return {0.5 * (b.theta_min + b.theta_max), 0.5 * (b.rho_gene_min + b.rho_gene_max)};
}

Genotype genotype_of(const LogEntry& entry) { return {entry.theta, entry.log10_rho}; }

std::string valid_names_text() {
  std::string text;
  for (const std::string& name : optimiser_names()) text += (text.empty() ? "" : ", ") + name;
  return text;
}

void check_request(const OptimiseRequest& r) {
  if (r.budget <= 0)
    throw std::invalid_argument(fmt::format("budget = {}: must be > 0 simulations", r.budget));
  if (r.simulations_per_evaluation <= 0)
    throw std::invalid_argument(fmt::format("simulations per evaluation = {}: must be > 0",
                                            r.simulations_per_evaluation));
}

}  // namespace

std::string_view to_string(RoundPolicy policy) {
  return policy == RoundPolicy::fixed ? "crn" : "fresh";
}

RoundPolicy parse_round_policy(std::string_view text, std::string_view field) {
  if (text == "crn" || text == "fixed") return RoundPolicy::fixed;
  if (text == "fresh") return RoundPolicy::fresh;
  throw std::invalid_argument(fmt::format(
      "{} = \"{}\": allowed: \"crn\" (one round for every call: common random numbers) or "
      "\"fresh\" (a new round per call)", field, text));
}

void validate(const OptimiserOptions& o) {
  validate(o.ga);
  if (o.ga.rho_encoding != RhoEncoding::log10)
    throw std::invalid_argument("optimiser: ga.rho_encoding must be log10 (the optimisers search "
                                "(θ, log10 ρ))");
  const auto positive = [](std::string_view field, double v) {
    if (!std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(fmt::format("{} = {}: must be a finite number > 0", field, v));
  };
  positive("step_theta", o.step_theta);
  positive("step_log_rho", o.step_log_rho);
  const auto non_negative = [](std::string_view field, double v) {
    if (!std::isfinite(v) || v < 0.0)
      throw std::invalid_argument(fmt::format("{} = {}: must be a finite number >= 0", field, v));
  };
  non_negative("xtol_theta", o.xtol_theta);
  non_negative("xtol_log_rho", o.xtol_log_rho);
  if (!std::isfinite(o.ga_fraction) || o.ga_fraction <= 0.0 || o.ga_fraction >= 1.0)
    throw std::invalid_argument(
        fmt::format("ga_fraction = {}: must be in (0, 1)", o.ga_fraction));
}

Ledger::Ledger(const Objective& objective, const OptimiseRequest& request, OptimiserRun& run,
               RhoEncoding encoding)
    : objective_(objective),
      budget_(request.budget),
      limit_(request.budget),
      cost_(request.simulations_per_evaluation),
      run_(run),
      encoding_(encoding) {
  check_request(request);
}

void Ledger::limit(long simulations) { limit_ = std::min(simulations, budget_); }

std::vector<fitness::Evaluation> Ledger::evaluate(std::span<const fitness::Candidate> candidates,
                                                  std::uint64_t round, std::string_view phase) {
  if (static_cast<long>(candidates.size()) > affordable()) throw BudgetExhausted{};
  std::vector<fitness::Evaluation> out = objective_(candidates, round);
  if (out.size() != candidates.size())
    throw std::logic_error(fmt::format("objective returned {} evaluations for {} candidates",
                                       out.size(), candidates.size()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const fitness::Evaluation& e = out[i];
    if (e.simulations > cost_ || e.simulations < 0)
      throw std::logic_error(fmt::format(
          "objective used {} simulations for one candidate, declared at most {}: the budget "
          "cannot be guaranteed", e.simulations, cost_));
    LogEntry entry;
    entry.phase = std::string(phase);
    entry.round = round;
    entry.theta = candidates[i].theta;
    entry.rho = candidates[i].rho;
    entry.log10_rho = encode(candidates[i], encoding_).rho_gene;
    entry.fitness = score(e);
    entry.valid = std::isfinite(entry.fitness);
    entry.simulations = e.simulations;
    run_.simulations += e.simulations;
    entry.cumulative = run_.simulations;
    run_.log.push_back(std::move(entry));
    const std::size_t index = run_.log.size() - 1;
    if (run_.log.back().valid &&
        (!run_.best || run_.log.back().fitness > run_.log[*run_.best].fitness))
      run_.best = index;
  }
  return out;
}

Objective Ledger::checked(std::string_view phase) {
  return [this, name = std::string(phase)](std::span<const fitness::Candidate> candidates,
                                           std::uint64_t round) {
    return evaluate(candidates, round, name);
  };
}

std::optional<std::size_t> best_in_prefix(std::span<const LogEntry> log, std::size_t count) {
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < std::min(count, log.size()); ++i)
    if (log[i].valid && (!best || log[i].fitness > log[*best].fitness)) best = i;
  return best;
}

std::optional<std::size_t> best_at(std::span<const LogEntry> log, long simulations) {
  std::size_t count = 0;
  while (count < log.size() && log[count].cumulative <= simulations) ++count;
  return best_in_prefix(log, count);
}

std::vector<std::string> optimiser_names() {
  std::vector<std::string> names{"ga"};
  for (const std::string& a : nlopt_algorithm_names()) names.push_back(a);
  for (const std::string& a : nlopt_algorithm_names()) names.push_back(std::string(kChainPrefix) + a);
  return names;
}

Optimiser make_optimiser(std::string_view name, const OptimiserOptions& options) {
  validate(options);
  const std::string label(name);
  if (name == "ga") {
    return {label, [options](const Objective& objective, const OptimiseRequest& request) {
              OptimiserRun run;
              Ledger ledger(objective, request, run);
              ga_phase(options, ledger, run, request.seed, request.round_base);
              return run;
            }};
  }
  if (is_nlopt_algorithm(name)) {
    return {label, [options, label](const Objective& objective, const OptimiseRequest& request) {
              OptimiserRun run;
              Ledger ledger(objective, request, run);
              nlopt_phase(label, options, ledger, run,
                          request.start.value_or(centre(options.ga.bounds)), request.seed,
                          request.round_base);
              return run;
            }};
  }
  if (name.starts_with(kChainPrefix) && is_nlopt_algorithm(name.substr(kChainPrefix.size()))) {
    const std::string algorithm(name.substr(kChainPrefix.size()));
    return {label, [options, algorithm](const Objective& objective, const OptimiseRequest& request) {
              OptimiserRun run;
              Ledger ledger(objective, request, run);
              // The GA's share, then NLopt from the GA's best-so-far on rounds the GA never used.
              ledger.limit(static_cast<long>(std::floor(options.ga_fraction *
                                                        static_cast<double>(request.budget))));
              const std::uint64_t rounds =
                  ga_phase(options, ledger, run, request.seed, request.round_base);
              ledger.limit(request.budget);
              const Genotype from = run.best ? genotype_of(run.log[*run.best])
                                             : request.start.value_or(centre(options.ga.bounds));
              nlopt_phase(algorithm, options, ledger, run, from,
                          sim::derive_seed(request.seed, {sim::stream_id(sim::Stream::optimiser), 3}),
                          request.round_base + rounds);
              return run;
            }};
  }
  throw std::invalid_argument(
      fmt::format("unknown optimiser \"{}\"; valid: {}", name, valid_names_text()));
}

}  // namespace swarmtune::ga
