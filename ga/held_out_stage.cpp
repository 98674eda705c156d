#include "ga/held_out_stage.h"

#include <stdexcept>
#include <vector>

#include "ga/breed.h"
#include "ga/space.h"

namespace swarmtune::ga {

RunOutcome held_out_stage(const RunSpec& spec, RunFolder& folder, const Objective& held_out, const RunHooks& hooks) {
  const Checkpoint& c = folder.checkpoint();
  RunOutcome outcome;
  outcome.generations_done = c.state.generation;
  outcome.simulations = c.simulations;

  std::vector<fitness::Candidate> finalists;
  for (const Ranked& r : c.last_top) finalists.push_back(decode(r.genotype, spec.ga));
  if (hooks.on_held_out) hooks.on_held_out(static_cast<int>(finalists.size()));
  std::vector<fitness::Evaluation> scored;
  const int n_finalists = static_cast<int>(finalists.size());
  // One batch, so that under common random numbers the robot engine runs each held-out trial once
  // for all finalists (sim::simulate_shared). A stop request is honoured after it, or within it by
  // an objective that throws fitness::Stopped (evolve's evaluator asks between trials); the
  // checkpoint already holds everything and a resume redoes the phase.
  try {
    scored = held_out(finalists, 0);
  } catch (const fitness::Stopped&) {  // a held-out objective that honours stop requests itself
    outcome.stopped_in_held_out = true;
    return outcome;
  }
  if (hooks.on_held_out_progress) hooks.on_held_out_progress(n_finalists, n_finalists);
  if (scored.size() != finalists.size())
    throw std::runtime_error("the held-out objective returned the wrong number of evaluations");
  if (hooks.stop_requested && hooks.stop_requested()) {
    outcome.stopped_in_held_out = true;
    return outcome;
  }
  std::vector<double> scores;
  for (const fitness::Evaluation& e : scored) {
    scores.push_back(score(e));
    outcome.held_out_simulations += e.simulations;
  }
  folder.append_held_out(scored);

  const std::vector<std::size_t> order = rank_by_fitness(scores);
  for (std::size_t k = 0; k < order.size() && static_cast<int>(k) < spec.ga.hall_of_fame; ++k) {
    const std::size_t i = order[k];
    outcome.hall_of_fame.push_back({c.last_top[i].genotype, finalists[i], c.last_top[i].fitness, scored[i]});
  }
  folder.write_best(outcome, finalists.size());
  outcome.finished = true;
  return outcome;
}

}  // namespace swarmtune::ga
