#include "ga/optimisers/nlopt.h"

#include <array>
#include <cmath>
#include <exception>
#include <stdexcept>

#include <fmt/format.h>
#include <nlopt.hpp>

#include "ga/optimisers/family.h"
#include "sim/rng.h"

namespace swarmtune::ga {
namespace {

struct AlgorithmEntry {
  const char* name;
  nlopt::algorithm algorithm;
  bool local;
};

constexpr std::array<AlgorithmEntry, 8> kAlgorithms{{
    {"LN_SBPLX", nlopt::LN_SBPLX, true},
    {"LN_BOBYQA", nlopt::LN_BOBYQA, true},
    {"LN_COBYLA", nlopt::LN_COBYLA, true},
    {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD, true},
    {"GN_DIRECT_L", nlopt::GN_DIRECT_L, false},
    {"GN_CRS2_LM", nlopt::GN_CRS2_LM, false},
    {"GN_ESCH", nlopt::GN_ESCH, false},
    {"GN_ISRES", nlopt::GN_ISRES, false},
}};

const AlgorithmEntry* find(std::string_view name) {
  for (const AlgorithmEntry& entry : kAlgorithms)
    if (name == entry.name) return &entry;
  return nullptr;
}

// What the callback shares with the phase loop. NLopt only sees a void*.
struct CallbackState {
  Ledger* ledger = nullptr;
  const GaConfig* space = nullptr;  // decodes x (the space's genes)
  std::string_view phase;
  RoundPolicy rounds = RoundPolicy::fixed;
  std::uint64_t round_base = 0;
  std::uint64_t* calls = nullptr;  // across restarts, so fresh rounds never repeat
  long evaluations = 0;            // this attempt
  bool budget_spent = false;
  std::exception_ptr error;  // the objective's own exception, rethrown afterwards
};

double callback(unsigned n, const double* x, double* gradient, void* data) {
  (void)gradient;  // derivative-free algorithms only: NLopt passes no gradient
  auto& state = *static_cast<CallbackState*>(data);
  try {
    if (state.ledger->affordable() <= 0) {
      state.budget_spent = true;
      throw nlopt::forced_stop();
    }
    const fitness::Candidate candidate = decode(from_genes(std::span(x, n)), *state.space);
    const std::uint64_t round = state.rounds == RoundPolicy::fixed ? state.round_base : state.round_base + *state.calls;
    ++*state.calls;
    const std::vector<fitness::Evaluation> e = state.ledger->evaluate(std::span(&candidate, 1), round, state.phase);
    ++state.evaluations;
    const double f = score(e.front());
    return std::isfinite(f) ? f : -1.0;
  } catch (const nlopt::forced_stop&) {
    throw;
  } catch (const BudgetExhausted&) {
    state.budget_spent = true;
  } catch (...) {
    state.error = std::current_exception();
  }
  throw nlopt::forced_stop();
}

std::string result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    default: return fmt::format("nlopt result {}", static_cast<int>(r));
  }
}

}  // namespace

std::vector<std::string> nlopt_algorithm_names() {
  std::vector<std::string> names;
  for (const AlgorithmEntry& entry : kAlgorithms) names.emplace_back(entry.name);
  return names;
}

bool is_local_algorithm(std::string_view name) {
  const AlgorithmEntry* entry = find(name);
  return entry != nullptr && entry->local;
}

void nlopt_phase(std::string_view algorithm, const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run,
                 const Genotype& start, std::uint64_t seed, std::uint64_t round_base) {
  const AlgorithmEntry* entry = find(algorithm);
  if (entry == nullptr) {
    std::string valid;
    for (const std::string& name : nlopt_algorithm_names()) valid += (valid.empty() ? "" : ", ") + name;
    throw std::invalid_argument(fmt::format("unknown NLopt algorithm \"{}\"; valid: {}", algorithm, valid));
  }
  const std::vector<Parameter> space = parameters(options.ga);
  const unsigned n = static_cast<unsigned>(space.size());
  std::vector<double> lower, upper, step, xtol;
  for (const Parameter& p : space) {
    lower.push_back(p.gene_lo());
    upper.push_back(p.gene_hi());
  }
  // The paper's θ and ρ gene: the configured steps and tolerances; every other gene (a program's
  // all): the same fractions of its range as θ's (0.2 and 1e-3).
  const std::size_t paper = is_paper_space(options.ga) ? 2 : 0;
  if (paper == 2) {
    step = {options.step_theta, options.step_log_rho};
    xtol = {options.xtol_theta, options.xtol_log_rho};
  }
  for (std::size_t i = paper; i < space.size(); ++i) {
    step.push_back(0.2 * (upper[i] - lower[i]));
    xtol.push_back(1e-3 * (upper[i] - lower[i]));
  }
  // Restart points come from their own stream, so they do not depend on what NLopt drew.
  sim::Rng restart_rng(sim::derive_seed(seed, {sim::stream_id(sim::Stream::optimiser), 1}));
  Genotype x0 = start.genes.size() == space.size() ? clip(start, options.ga) : box_centre(options.ga);
  std::uint64_t calls = 0;
  for (std::uint64_t attempt = 0;; ++attempt) {
    if (ledger.affordable() <= 0) {
      run.stops.push_back(fmt::format("{}: budget spent", algorithm));
      return;
    }
    nlopt::opt opt(entry->algorithm, n);
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    CallbackState state;
    state.ledger = &ledger;
    state.space = &options.ga;
    state.phase = entry->name;
    state.rounds = options.rounds;
    state.round_base = round_base;
    state.calls = &calls;
    opt.set_max_objective(callback, &state);
    // 0 disables a criterion (NLopt's convention): no f-tolerance, so noise in the fitness
    // cannot make a run look converged; only the x-resolution (OptimiserOptions) and the budget.
    opt.set_xtol_rel(0.0);
    opt.set_xtol_abs(xtol);
    opt.set_ftol_rel(0.0);
    opt.set_ftol_abs(0.0);
    if (entry->local) opt.set_initial_step(step);
    std::vector<double> x = x0.genes;
    double best = 0.0;
    std::string stop;
    // NLopt's generator is thread-local: seed it here, in the thread that runs optimize().
    nlopt::srand(
        static_cast<unsigned long>(sim::derive_seed(seed, {sim::stream_id(sim::Stream::optimiser), 2, attempt})));
    try {
      stop = result_name(opt.optimize(x, best));
    } catch (const nlopt::forced_stop&) {
      stop = "forced stop";
    } catch (const nlopt::roundoff_limited&) {
      stop = "roundoff limited";
    } catch (const std::exception& e) {
      if (!state.error) stop = e.what();
    }
    if (state.error) std::rethrow_exception(state.error);
    if (state.budget_spent) {
      run.stops.push_back(fmt::format("{} run {}: budget spent", algorithm, attempt + 1));
      return;
    }
    run.stops.push_back(
        fmt::format("{} run {}: {} after {} evaluations", algorithm, attempt + 1, stop, state.evaluations));
    if (!options.restart) return;
    if (state.evaluations == 0) {  // it cannot make progress; restarting would loop for ever
      run.stops.push_back(fmt::format("{}: stopped without evaluating; not restarted", algorithm));
      return;
    }
    std::vector<double> restart;
    for (unsigned i = 0; i < n; ++i) restart.push_back(restart_rng.uniform(lower[i], upper[i]));
    x0 = from_genes(restart);
  }
}

OptimiserFamily nlopt_family() {
  return {"NLopt", nlopt_algorithm_names, [](std::string_view name, const OptimiserOptions& options) {
            return ledgered(std::string(name), options.ga,
                            [options, algorithm = std::string(name)](Ledger& ledger, OptimiserRun& run,
                                                                     const OptimiseRequest& request) {
                              nlopt_phase(algorithm, options, ledger, run,
                                          request.start.value_or(box_centre(options.ga)), request.seed,
                                          request.round_base);
                            });
          }};
}

}  // namespace swarmtune::ga
