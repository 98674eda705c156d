#pragma once
// What every optimiser in ga/ optimises: a batch objective. It scores candidates on round
// `round` of its trials (the GA passes the generation; an optimiser that evaluates one point at
// a time may pass its evaluation index), and says how many simulations each score cost, so
// budgets can be counted in simulations rather than evaluations. Must be deterministic in
// (candidates, round): that is what makes runs repeat and resume exactly.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "fitness/evaluator.h"

namespace swarmtune::ga {

using Objective = std::function<std::vector<fitness::Evaluation>(
    std::span<const fitness::Candidate> candidates, std::uint64_t round)>;

// The parallel evaluator as an objective on one stream (training trials or held-out ones).
// The evaluator must outlive the objective.
inline Objective evaluator_objective(fitness::Evaluator& evaluator,
                                     sim::Stream purpose = sim::Stream::trial) {
  return [&evaluator, purpose](std::span<const fitness::Candidate> candidates,
                               std::uint64_t round) {
    return evaluator.evaluate(candidates, round, purpose);
  };
}

// The score an optimiser ranks by: the fitness, or NaN for an invalid evaluation (ranks last).
double score(const fitness::Evaluation& evaluation);

}  // namespace swarmtune::ga
