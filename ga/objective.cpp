#include "ga/objective.h"

#include <stdexcept>
#include <utility>

#include <fmt/format.h>

namespace swarmtune::ga {

std::string_view to_string(Direction direction) { return direction == Direction::minimize ? "minimize" : "maximize"; }

Direction parse_direction(std::string_view text, std::string_view field) {
  if (text == "maximize") return Direction::maximize;
  if (text == "minimize") return Direction::minimize;
  throw std::invalid_argument(fmt::format(
      "{} = \"{}\": allowed: \"maximize\" (higher is better, the default) or \"minimize\" (lower is better)", field,
      text));
}

double oriented(double value, Direction direction) { return direction == Direction::minimize ? -value : value; }

namespace {
void orient(fitness::FitnessSummary& s, Direction direction) {
  if (direction == Direction::maximize) return;
  // [lo, hi] of the value is [−hi, −lo] of its negation.
  s.fitness = -s.fitness;
  const double lo = s.ci_low;
  s.ci_low = -s.ci_high;
  s.ci_high = -lo;
}
}  // namespace

fitness::Evaluation oriented(fitness::Evaluation evaluation, Direction direction) {
  orient(evaluation.overall, direction);
  for (fitness::FitnessSummary& v : evaluation.per_variant) orient(v, direction);
  return evaluation;
}

namespace {
// A batch objective (candidates and a round or an instance in, evaluations out) whose
// evaluations are oriented; with maximize the objective itself.
template <class Key, class Batch>
Batch oriented_batches(Batch objective, Direction direction) {
  if (direction == Direction::maximize) return objective;
  return [objective = std::move(objective), direction](std::span<const fitness::Candidate> candidates, Key key) {
    std::vector<fitness::Evaluation> out = objective(candidates, key);
    for (fitness::Evaluation& e : out) e = oriented(std::move(e), direction);
    return out;
  };
}
}  // namespace

Objective directed(Objective objective, Direction direction) {
  return oriented_batches<std::uint64_t>(std::move(objective), direction);
}

InstanceObjective directed_instances(InstanceObjective objective, Direction direction) {
  return oriented_batches<std::size_t>(std::move(objective), direction);
}

}  // namespace swarmtune::ga
