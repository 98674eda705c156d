#include "ga/optimiser.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "ga/optimisers/family.h"

namespace swarmtune::ga {
namespace {

std::string valid_names_text() {
  std::string text;
  for (const std::string& name : optimiser_names()) text += (text.empty() ? "" : ", ") + name;
  return text;
}

void check_request(const OptimiseRequest& r) {
  if (r.budget <= 0) throw std::invalid_argument(fmt::format("budget = {}: must be > 0 simulations", r.budget));
  if (r.simulations_per_evaluation <= 0)
    throw std::invalid_argument(
        fmt::format("simulations per evaluation = {}: must be > 0", r.simulations_per_evaluation));
}

}  // namespace

std::string_view to_string(RoundPolicy policy) { return policy == RoundPolicy::fixed ? "crn" : "fresh"; }

RoundPolicy parse_round_policy(std::string_view text, std::string_view field) {
  if (text == "crn" || text == "fixed") return RoundPolicy::fixed;
  if (text == "fresh") return RoundPolicy::fresh;
  throw std::invalid_argument(
      fmt::format("{} = \"{}\": allowed: \"crn\" (one round for every call: common random numbers) or "
                  "\"fresh\" (a new round per call)",
                  field, text));
}

void validate(const OptimiserOptions& o) {
  validate(o.ga);
  if (o.ga.rho_encoding != RhoEncoding::log10)
    throw std::invalid_argument(
        "optimiser: ga.rho_encoding must be log10 (the optimisers search "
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
  if (o.es_population != 0 && (o.es_population < 5 || o.es_population > 100'000))
    throw std::invalid_argument(
        fmt::format("es_population = {}: must be 0 (4 + 3 ln n, at least 5) or in [5, 100000] (pagmo's cmaes "
                    "needs 5)",
                    o.es_population));
  if (!std::isfinite(o.es_sigma0) || o.es_sigma0 <= 0.0 || o.es_sigma0 > 1.0)
    throw std::invalid_argument(
        fmt::format("es_sigma0 = {}: must be in (0, 1] (a fraction of each gene's range)", o.es_sigma0));
  if (!std::isfinite(o.ga_fraction) || o.ga_fraction <= 0.0 || o.ga_fraction >= 1.0)
    throw std::invalid_argument(fmt::format("ga_fraction = {}: must be in (0, 1)", o.ga_fraction));
  if (o.rscript.empty())
    throw std::invalid_argument("rscript = \"\": must name the R interpreter irace runs in (e.g. Rscript)");
}

Ledger::Ledger(const Objective& objective, const OptimiseRequest& request, OptimiserRun& run, const GaConfig& space)
    : objective_(objective),
      budget_(request.budget),
      limit_(request.budget),
      cost_(request.simulations_per_evaluation),
      run_(run),
      space_(space) {
  check_request(request);
}

void Ledger::limit(long simulations) { limit_ = std::min(simulations, budget_); }

std::vector<fitness::Evaluation> Ledger::evaluate(std::span<const fitness::Candidate> candidates, std::uint64_t round,
                                                  std::string_view phase) {
  if (static_cast<long>(candidates.size()) > affordable()) throw BudgetExhausted{};
  std::vector<fitness::Evaluation> out = objective_(candidates, round);
  if (out.size() != candidates.size())
    throw std::logic_error(
        fmt::format("objective returned {} evaluations for {} candidates", out.size(), candidates.size()));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const fitness::Evaluation& e = out[i];
    if (e.simulations > cost_ || e.simulations < 0)
      throw std::logic_error(
          fmt::format("objective used {} simulations for one candidate, declared at most {}: the budget "
                      "cannot be guaranteed",
                      e.simulations, cost_));
    LogEntry entry;
    entry.phase = std::string(phase);
    entry.round = round;
    entry.genes = encode(candidates[i], space_).genes;
    entry.values = point_values(candidates[i], space_);
    entry.fitness = score(e);
    entry.valid = std::isfinite(entry.fitness);
    entry.simulations = e.simulations;
    run_.simulations += e.simulations;
    entry.cumulative = run_.simulations;
    run_.log.push_back(std::move(entry));
    const std::size_t index = run_.log.size() - 1;
    if (run_.log.back().valid && (!run_.best || run_.log.back().fitness > run_.log[*run_.best].fitness))
      run_.best = index;
    if (!run_.log.back().valid && first_error_.empty()) first_error_ = e.error.empty() ? "no reason given" : e.error;
  }
  if (!run_.best && run_.log.size() >= kFailFastEvaluations)
    throw std::runtime_error(
        fmt::format("the first {} evaluations all failed, so the objective cannot be tuned; the first: {}",
                    run_.log.size(), first_error_));
  return out;
}

Objective Ledger::checked(std::string_view phase) {
  return [this, name = std::string(phase)](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    return evaluate(candidates, round, name);
  };
}

Genotype genotype_of(const LogEntry& entry) { return Genotype{entry.genes}; }

fitness::Candidate candidate_of(const LogEntry& entry, const GaConfig& config) {
  fitness::Candidate c = decode(genotype_of(entry), config);
  // The values as evaluated (decode's 10^g of a logged log10 ρ could differ from ρ by an ulp).
  if (is_paper_space(config) && entry.values.size() >= 2) {
    c.theta = entry.values[0];
    c.rho = entry.values[1];
  }
  const std::size_t first = is_paper_space(config) ? 2 : 0;
  for (std::size_t i = 0; i < c.extra.size() && first + i < entry.values.size(); ++i)
    c.extra[i].value = entry.values[first + i];
  return c;
}

std::vector<double> point_values(const fitness::Candidate& candidate, const GaConfig& config) {
  std::vector<double> out;
  if (is_paper_space(config)) out = {candidate.theta, candidate.rho};
  for (const Parameter& p : config.declared) {
    double value = p.start_value();
    for (const fitness::Setting& s : candidate.extra)
      if (s.key == p.name) value = s.value;
    out.push_back(value);
  }
  return out;
}

std::vector<std::string> point_columns(const GaConfig& config) {
  std::vector<std::string> out;
  if (is_paper_space(config)) out = {"theta", "log10_rho", "rho"};
  for (const Parameter& p : config.declared) out.push_back(p.name);
  return out;
}

std::vector<std::string> point_cells(const LogEntry& entry, const GaConfig& config) {
  std::vector<std::string> out;
  const std::vector<Parameter> space = parameters(config);
  std::size_t first = 0;
  if (is_paper_space(config)) {
    out = {fmt::format("{}", entry.values.at(0)), fmt::format("{}", entry.genes.at(1)),
           fmt::format("{}", entry.values.at(1))};
    first = 2;
  }
  for (std::size_t i = first; i < space.size() && i < entry.values.size(); ++i)
    out.push_back(value_cell(space[i], entry.values[i]));
  return out;
}

std::string value_cell(const Parameter& parameter, double value) {
  return parameter.type == ParameterType::categorical ? parameter.text(value) : fmt::format("{}", value);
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

const LogEntry* answer_at(const OptimiserRun& run, long simulations) {
  if (!run.answers.empty()) {
    const LogEntry* answer = nullptr;
    for (const LogEntry& a : run.answers)
      if (a.cumulative <= simulations) answer = &a;
    return answer;
  }
  const std::optional<std::size_t> best = best_at(run.log, simulations);
  return best ? &run.log[*best] : nullptr;
}

std::vector<std::string> optimiser_names() {
  std::vector<std::string> names;
  for (const OptimiserFamily& family : optimiser_families())
    for (std::string& name : family.names()) names.push_back(std::move(name));
  return names;
}

Optimiser make_optimiser(std::string_view name, const OptimiserOptions& options) {
  validate(options);
  for (const OptimiserFamily& family : optimiser_families())
    for (const std::string& known : family.names())
      if (known == name) return family.make(name, options);
  throw std::invalid_argument(fmt::format("unknown optimiser \"{}\"; valid: {}", name, valid_names_text()));
}

}  // namespace swarmtune::ga
