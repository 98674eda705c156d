#include "ga/optimisers/ga.h"

#include <bit>
#include <map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "ga/generational.h"
#include "ga/optimisers/family.h"

namespace swarmtune::ga {

std::uint64_t ga_phase(const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run, std::uint64_t seed,
                       std::uint64_t round_base) {
  const GaConfig& config = options.ga;
  GaState state = start(config, seed);
  const Objective checked = ledger.checked("ga");
  for (;;) {
    const std::uint64_t round = round_base + state.generation;
    const std::vector<fitness::Candidate> candidates = ask(config, state);
    std::vector<fitness::Candidate> distinct;
    if (options.deduplicate) {
      std::map<std::vector<std::uint64_t>, bool> seen;
      for (const fitness::Candidate& c : candidates) {
        std::vector<std::uint64_t> key = {std::bit_cast<std::uint64_t>(c.theta), std::bit_cast<std::uint64_t>(c.rho)};
        for (const fitness::Setting& s : c.extra) key.push_back(std::bit_cast<std::uint64_t>(s.value));
        if (seen.emplace(std::move(key), true).second) distinct.push_back(c);
      }
    } else {
      distinct = candidates;
    }
    const long affordable = ledger.affordable();
    if (static_cast<long>(distinct.size()) > affordable) {
      if (affordable > 0) {
        distinct.resize(static_cast<std::size_t>(affordable));
        ledger.evaluate(distinct, round, "ga");
      }
      run.stops.push_back(fmt::format("ga: budget spent; generation {} truncated to {} of {} distinct genotypes",
                                      state.generation, affordable > 0 ? affordable : 0, candidates.size()));
      return state.generation + 1;
    }
    const std::vector<fitness::Evaluation> evaluations =
        evaluate_population(checked, candidates, round, options.deduplicate);
    const GenerationStats stats = summarise(state, evaluations);
    tell(config, seed, state, stats);
  }
}

OptimiserFamily ga_family() {
  return {"the paper's GA", [] { return std::vector<std::string>{"ga"}; },
          [](std::string_view name, const OptimiserOptions& options) {
            return ledgered(std::string(name), options.ga,
                            [options](Ledger& ledger, OptimiserRun& run, const OptimiseRequest& request) {
                              ga_phase(options, ledger, run, request.seed, request.round_base);
                            });
          }};
}

}  // namespace swarmtune::ga
