// The run loop of `swarmtune evolve`: ask, evaluate, tell, one generation at a time, each kept
// by a checkpoint before the next begins. The run folder (run_folder.cpp) does the files; the
// held-out stage (held_out_stage.cpp) chooses the answer.

#include "ga/run.h"

#include <chrono>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "ga/held_out_stage.h"
#include "ga/run_folder.h"
#include "ga/space.h"

namespace swarmtune::ga {

RunOutcome run_evolution(const RunSpec& spec, const Objective& training_objective, const Objective& held_out_objective,
                         const RunHooks& hooks) {
  validate(spec.ga);
  // The GA and the held-out stage rank higher first: a minimised objective reaches them negated,
  // and the run folder writes each value back in the user's sense (ga/objective.h, oriented).
  const Objective training = directed(training_objective, spec.ga.direction);
  const Objective held_out = directed(held_out_objective, spec.ga.direction);
  const GaConfig& config = spec.ga;
  RunFolder folder(spec);
  Checkpoint& c = folder.checkpoint();
  if (folder.complete()) {
    RunOutcome complete;
    complete.finished = complete.was_complete = true;
    complete.generations_done = c.state.generation;
    complete.simulations = c.simulations;
    return complete;
  }

  using Clock = std::chrono::steady_clock;
  const auto session_start = Clock::now();
  const double wall_before = c.wall_seconds;
  const long simulations_before = c.simulations;
  const std::uint64_t generation_before = c.state.generation;
  const auto total = static_cast<std::uint64_t>(config.generations);
  auto session_seconds = [&] { return std::chrono::duration<double>(Clock::now() - session_start).count(); };

  while (c.state.generation < total) {
    const std::vector<fitness::Candidate> candidates = ask(config, c.state);
    std::vector<fitness::Evaluation> evaluations;
    try {
      evaluations = evaluate_population(training, candidates, c.state.generation, spec.deduplicate);
    } catch (const fitness::Stopped&) {  // a training objective that honours stop requests (SIGTERM)
      RunOutcome stopped;
      stopped.stopped_mid_generation = true;  // the generation in flight is dropped, the checkpoint kept
      stopped.generations_done = c.state.generation;
      stopped.simulations = c.simulations;
      return stopped;
    }
    if (evaluations.size() != candidates.size())
      throw std::runtime_error(fmt::format("the objective returned {} evaluations for {} candidates",
                                           evaluations.size(), candidates.size()));
    const GenerationStats stats = summarise(c.state, evaluations);
    // An objective that fails on every evaluation of the run's first generation is broken (a
    // program that always exits non-zero, a setting that makes every scenario invalid): stop at
    // once with its reason instead of spending the whole budget on it.
    if (c.state.generation == 0 && stats.invalid == static_cast<int>(evaluations.size()))
      throw std::runtime_error(fmt::format(
          "every evaluation of generation 0 failed ({} of {}), so the objective cannot be tuned; the first: {}",
          stats.invalid, evaluations.size(),
          evaluations.empty() || evaluations.front().error.empty() ? "no reason given" : evaluations.front().error));
    c.simulations += stats.simulations;
    c.wall_seconds = wall_before + session_seconds();

    folder.append_generation(c.state, stats, evaluations);
    c.last_top = top_distinct(c.state, stats, evaluations, config.reevaluate_top);
    const fitness::Candidate best = evaluations[stats.best].candidate;
    tell(config, spec.seed, c.state, stats);
    folder.commit();

    if (hooks.on_generation) {
      GenerationReport report;
      report.stats = &stats;
      report.direction = config.direction;
      report.best = best;
      report.best_point = point_text(best, config);
      report.generations_done = c.state.generation;
      report.generations_total = total;
      report.simulations = c.simulations;
      report.wall_seconds = c.wall_seconds;
      report.session_seconds = session_seconds();
      report.session_simulations = c.simulations - simulations_before;
      report.session_generations = c.state.generation - generation_before;
      for (const fitness::Evaluation& e : evaluations)
        if (!e.valid) {
          report.first_invalid = e.error.empty() ? "no reason given" : e.error;
          break;
        }
      hooks.on_generation(report);
    }
    if (c.state.generation < total && hooks.stop_requested && hooks.stop_requested()) {
      RunOutcome stopped;
      stopped.generations_done = c.state.generation;
      stopped.simulations = c.simulations;
      return stopped;
    }
  }
  // The answer: the last generation's best distinct genotypes on trials never used in training.
  return held_out_stage(spec, folder, held_out, hooks);
}

}  // namespace swarmtune::ga
