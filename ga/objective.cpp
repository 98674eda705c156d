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

Objective directed(Objective objective, Direction direction) {
  if (direction == Direction::maximize) return objective;
  return [objective = std::move(objective), direction](std::span<const fitness::Candidate> candidates,
                                                       std::uint64_t round) {
    std::vector<fitness::Evaluation> out = objective(candidates, round);
    for (fitness::Evaluation& e : out) e = oriented(std::move(e), direction);
    return out;
  };
}

InstanceObjective directed_instances(InstanceObjective objective, Direction direction) {
  if (direction == Direction::maximize) return objective;
  return [objective = std::move(objective), direction](std::span<const fitness::Candidate> candidates,
                                                       std::size_t instance) {
    std::vector<fitness::Evaluation> out = objective(candidates, instance);
    for (fitness::Evaluation& e : out) e = oriented(std::move(e), direction);
    return out;
  };
}

}  // namespace swarmtune::ga
