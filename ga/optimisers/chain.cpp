// "ga+NAME": the GA for its share of the budget, then the NLopt algorithm NAME from the GA's
// best-so-far, on rounds the GA never used.

#include <cmath>
#include <string>

#include "ga/optimisers/family.h"
#include "ga/optimisers/ga.h"
#include "ga/optimisers/nlopt.h"
#include "sim/rng.h"

namespace swarmtune::ga {
namespace {

constexpr std::string_view kChainPrefix = "ga+";

std::vector<std::string> chain_names() {
  std::vector<std::string> names;
  for (const std::string& a : nlopt_algorithm_names()) names.push_back(std::string(kChainPrefix) + a);
  return names;
}

Optimiser make_chain(std::string_view name, const OptimiserOptions& options) {
  const std::string algorithm(name.substr(kChainPrefix.size()));
  return ledgered(
      std::string(name), options.ga,
      [options, algorithm](Ledger& ledger, OptimiserRun& run, const OptimiseRequest& request) {
        ledger.limit(static_cast<long>(std::floor(options.ga_fraction * static_cast<double>(request.budget))));
        const std::uint64_t rounds = ga_phase(options, ledger, run, request.seed, request.round_base);
        ledger.limit(request.budget);
        const Genotype from =
            run.best ? genotype_of(run.log[*run.best]) : request.start.value_or(box_centre(options.ga));
        nlopt_phase(algorithm, options, ledger, run, from,
                    sim::derive_seed(request.seed, {sim::stream_id(sim::Stream::optimiser), 3}),
                    request.round_base + rounds);
      });
}

}  // namespace

OptimiserFamily chain_family() { return {"GA then NLopt", chain_names, make_chain}; }

}  // namespace swarmtune::ga
