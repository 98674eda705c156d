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

using Objective = std::function<std::vector<fitness::Evaluation>(std::span<const fitness::Candidate> candidates,
                                                                 std::uint64_t round)>;

// One simulation of each candidate on ONE training trial, instance `instance` of a fixed list
// (ga/irace.h: irace_instances()): what a racing optimiser (irace) spends its experiments on.
// Each evaluation's `simulations` is 1 and its fitness that one trial's; deterministic in
// (candidates, instance).
using InstanceObjective = std::function<std::vector<fitness::Evaluation>(std::span<const fitness::Candidate> candidates,
                                                                         std::size_t instance)>;

// The parallel evaluator as an objective on one stream (training trials or held-out ones).
// The evaluator must outlive the objective.
inline Objective evaluator_objective(fitness::Evaluator& evaluator, sim::Stream purpose = sim::Stream::trial) {
  return [&evaluator, purpose](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    return evaluator.evaluate(candidates, round, purpose);
  };
}

// The score an optimiser ranks by: the fitness, or NaN for an invalid evaluation (ranks last).
double score(const fitness::Evaluation& evaluation);

}  // namespace swarmtune::ga
