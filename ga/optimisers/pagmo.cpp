#include "ga/optimisers/pagmo.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <pagmo/algorithm.hpp>
#include <pagmo/algorithms/cmaes.hpp>
#include <pagmo/algorithms/xnes.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/types.hpp>

#include "ga/optimisers/family.h"
#include "sim/rng.h"

namespace swarmtune::ga {
namespace {

constexpr std::array<const char*, 2> kAlgorithms{"cmaes", "xnes"};

// What every copy of the problem shares with the phase loop (pagmo copies the problem into the
// population, so the problem itself holds only a pointer).
struct Context {
  Ledger* ledger = nullptr;
  std::string phase;
  const GaConfig* space = nullptr;   // the genes' bounds and decoding
  std::vector<double> lower, upper;  // gene units, per gene
  std::uint64_t round = 0;
  long evaluations = 0;  // this generation
};

Genotype from_unit(const pagmo::vector_double& u, const Context& c) {
  std::vector<double> g;
  for (std::size_t i = 0; i < u.size(); ++i) g.push_back(c.lower[i] + u[i] * (c.upper[i] - c.lower[i]));
  return clip(from_genes(g), *c.space);
}

double to_unit(double gene, double lo, double hi) { return hi > lo ? (gene - lo) / (hi - lo) : 0.5; }

// A pagmo user-defined problem: minimise −fitness over the unit box. Default-constructible and
// copyable, as pagmo requires.
struct UnitBoxProblem {
  Context* context = nullptr;

  pagmo::vector_double fitness(const pagmo::vector_double& u) const {
    const fitness::Candidate candidate = decode(from_unit(u, *context), *context->space);
    const std::vector<fitness::Evaluation> e =
        context->ledger->evaluate(std::span(&candidate, 1), context->round, context->phase);
    ++context->evaluations;
    const double f = score(e.front());
    return {std::isfinite(f) ? -f : 1.0};
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(context->lower.size(), 0.0), pagmo::vector_double(context->lower.size(), 1.0)};
  }
  std::string get_name() const { return "swarmtune training fitness on the unit box"; }
};

// λ = 4 + ⌊3 ln n⌋ (Hansen's default; 6 for two genes), at least 5 (pagmo's cmaes minimum).
std::size_t population_size(const OptimiserOptions& options, std::size_t dimension) {
  if (options.es_population > 0) return static_cast<std::size_t>(options.es_population);
  const auto lambda = 4 + static_cast<std::size_t>(std::floor(3.0 * std::log(static_cast<double>(dimension))));
  return std::max<std::size_t>(lambda, 5);
}

pagmo::algorithm make_algorithm(std::string_view name, const OptimiserOptions& o, unsigned seed) {
  // gen = 1 and memory = true: one generation per evolve(), the distribution kept between calls.
  // ftol = xtol = 0: never "converged" on noise. force_bounds: samples clipped to the box.
  constexpr double kAuto = -1.0;  // pagmo's "choose the learning rate yourself"
  if (name == "cmaes")
    return pagmo::algorithm{pagmo::cmaes(1, kAuto, kAuto, kAuto, kAuto, o.es_sigma0, 0.0, 0.0, true, true, seed)};
  return pagmo::algorithm{pagmo::xnes(1, kAuto, kAuto, kAuto, o.es_sigma0, 0.0, 0.0, true, true, seed)};
}

}  // namespace

std::vector<std::string> pagmo_algorithm_names() { return {kAlgorithms.begin(), kAlgorithms.end()}; }

bool is_pagmo_algorithm(std::string_view name) {
  return std::find(kAlgorithms.begin(), kAlgorithms.end(), name) != kAlgorithms.end();
}

void pagmo_phase(std::string_view algorithm, const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run,
                 const std::optional<Genotype>& start, std::uint64_t seed, std::uint64_t round_base) {
  if (!is_pagmo_algorithm(algorithm))
    throw std::invalid_argument(fmt::format("unknown pagmo algorithm \"{}\"; valid: cmaes, xnes", algorithm));
  const auto stream = sim::stream_id(sim::Stream::optimiser);
  Context context;
  context.ledger = &ledger;
  context.phase = std::string(algorithm);
  context.space = &options.ga;
  for (const Parameter& p : parameters(options.ga)) {
    context.lower.push_back(p.gene_lo());
    context.upper.push_back(p.gene_hi());
  }
  const std::size_t n = context.lower.size();
  const pagmo::problem problem{UnitBoxProblem{&context}};
  const std::size_t lambda = population_size(options, n);
  std::uint64_t generation = 0;  // across restarts, so fresh rounds never repeat
  const auto round_of = [&](std::uint64_t g) {
    return options.rounds == RoundPolicy::fixed ? round_base : round_base + g;
  };
  for (std::uint64_t attempt = 0;; ++attempt) {
    if (ledger.affordable() <= 0) {
      run.stops.push_back(fmt::format("{}: budget spent", algorithm));
      return;
    }
    // Each algorithm draws from paths of its own, so that cmaes and xnes given one seed (a
    // repeat of compare) start from different populations: independent runs, not one start twice.
    const std::uint64_t own = algorithm == "cmaes" ? 0 : 2;  // cmaes keeps the paths it always had
    sim::Rng rng(sim::derive_seed(seed, {stream, 4 + own, attempt}));
    const auto pagmo_seed = static_cast<unsigned>(sim::derive_seed(seed, {stream, 5 + own, attempt}) >> 32);
    pagmo::algorithm algo = make_algorithm(algorithm, options, pagmo_seed);
    long evaluations = 0;
    try {
      // The initial population: generation 0 of this attempt.
      context.round = round_of(generation);
      context.evaluations = 0;
      pagmo::population population{problem, 0u, pagmo_seed};
      for (std::size_t i = 0; i < lambda; ++i) {
        pagmo::vector_double u(n);
        for (double& ui : u) ui = rng.uniform();
        if (i == 0 && attempt == 0 && start && start->genes.size() == n) {
          const std::vector<double> s = clip(*start, options.ga).genes;
          for (std::size_t k = 0; k < n; ++k) u[k] = to_unit(s[k], context.lower[k], context.upper[k]);
        }
        population.push_back(u);
      }
      evaluations += context.evaluations;
      for (;;) {
        ++generation;
        context.round = round_of(generation);
        context.evaluations = 0;
        population = algo.evolve(population);
        evaluations += context.evaluations;
        if (context.evaluations == 0) break;  // it stopped on its own
      }
    } catch (const BudgetExhausted&) {
      run.stops.push_back(fmt::format("{} run {}: budget spent after {} evaluations", algorithm, attempt + 1,
                                      evaluations + context.evaluations));
      return;
    }
    run.stops.push_back(
        fmt::format("{} run {}: stopped on its own after {} evaluations", algorithm, attempt + 1, evaluations));
    if (!options.restart) return;
  }
}

}  // namespace swarmtune::ga

namespace swarmtune::ga {

OptimiserFamily pagmo_family() {
  return {"pagmo2", pagmo_algorithm_names, [](std::string_view name, const OptimiserOptions& options) {
            return ledgered(std::string(name), options.ga,
                            [options, algorithm = std::string(name)](Ledger& ledger, OptimiserRun& run,
                                                                     const OptimiseRequest& request) {
                              pagmo_phase(algorithm, options, ledger, run, request.start, request.seed,
                                          request.round_base);
                            });
          }};
}

}  // namespace swarmtune::ga
