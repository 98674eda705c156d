#pragma once
// What every optimiser in ga/ optimises: a batch objective. It scores candidates on round
// `round` of its trials (the GA passes the generation; an optimiser that evaluates one point at
// a time may pass its evaluation index), and says how many simulations each score cost, so
// budgets can be counted in simulations rather than evaluations. Must be deterministic in
// (candidates, round): that is what makes runs repeat and resume exactly.

#include <cstdint>
#include <functional>
#include <span>
#include <string_view>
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

// Which way a problem's value is better: --maximize (the default, and the paper's fitness) or
// --minimize (a program's cost, error, time), [ga] direction in a file.
enum class Direction { maximize, minimize };
std::string_view to_string(Direction direction);  // "maximize" | "minimize"
// Throws std::invalid_argument naming `field`, the text and the two words allowed.
Direction parse_direction(std::string_view text, std::string_view field);

// Every optimiser maximises: a minimised problem is handed to them as its negation, by wrapping
// its objective once (directed) where a run is set up, so no optimiser knows about directions.
// `oriented` turns a value between the user's sense and the optimisers' (higher is better): with
// minimize it negates, which is exact and its own inverse, so the same call turns a logged score
// back into the value the program printed; with maximize it is the identity (the paper's bytes).
double oriented(double value, Direction direction);
// The evaluation with its fitness, interval (bounds swapped) and each variant's fitness oriented.
fitness::Evaluation oriented(fitness::Evaluation evaluation, Direction direction);
// The objective whose evaluations are oriented; with maximize the objective itself.
Objective directed(Objective objective, Direction direction);
// (A name of its own: InstanceObjective and Objective may be one type where size_t is uint64_t.)
InstanceObjective directed_instances(InstanceObjective objective, Direction direction);

}  // namespace swarmtune::ga
