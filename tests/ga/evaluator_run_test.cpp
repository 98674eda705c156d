// The GA on the real parallel evaluator, with a fake engine in place of the robot simulator: a
// deterministic function of (θ, ρ, seed) producing an occupancy trace whose fitness peaks near
// θ = 1, ρ = 600. Checks what only the full stack can show: identical bytes on 1 and 4 threads,
// and an interrupted run resumed on another thread count equal to an uninterrupted one.

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/run.h"
#include "sim/io.h"
#include "sim/rng.h"
#include "tests/ga/fake_objective.h"
#include "tests/support/cli.h"

namespace swarmtune::ga {
namespace {

namespace fs = std::filesystem;
using swarmtune::test::without_wall;

// With probability q(θ, ρ) the whole group settles on the target at s = (1 − q)·T/2, otherwise on
// the other resource; the trace is sampled once a minute.
sim::OccupancyTrace fake_trace(const sim::Scenario& scenario, std::uint64_t seed) {
  const double q = testing::fake_quality(scenario.controller.theta, scenario.controller.rho);
  sim::Rng rng(seed);
  const int k = static_cast<int>(scenario.resources.size());
  const int target = scenario.target_index();
  const int chosen = rng.bernoulli(q) ? target : (target + 1) % k;
  const double start = (1.0 - q) * scenario.duration * 0.5 * (0.5 + rng.uniform());
  sim::OccupancyTrace trace;
  trace.robots = scenario.robots;
  trace.resources = k;
  trace.target = target;
  trace.duration = scenario.duration;
  trace.appears_at.assign(static_cast<std::size_t>(k), 0.0);
  for (double t = 0.0; t <= scenario.duration; t += 60.0) {
    trace.times.push_back(t);
    const bool settled = t >= start;
    trace.counts.push_back(settled ? 0.0 : scenario.robots);
    for (int r = 0; r < k; ++r) trace.counts.push_back(settled && r == chosen ? scenario.robots : 0.0);
  }
  return trace;
}

fitness::Protocol small_protocol() {
  fitness::Protocol protocol = fitness::paper_protocol();
  fitness::override_trials(protocol, 6);
  return protocol;
}

struct Stack {
  Stack(int threads, int held_out_trials)
      : protocol(small_protocol()),
        held(small_protocol()),
        training(fake_trace, protocol, {99, threads}),
        held_out(fake_trace, (fitness::override_trials(held, held_out_trials), held), {99, threads}) {}
  fitness::Protocol protocol, held;
  fitness::Evaluator training, held_out;
};

class EvaluatorRun : public swarmtune::test::TempDirTest {
 protected:
  EvaluatorRun() : TempDirTest("swarmtune_ga_eval_") {}
  RunSpec spec(const std::string& name) const {
    RunSpec s;
    s.ga.population = 16;
    s.ga.generations = 6;
    s.ga.held_out_trials = 20;
    s.ga.reevaluate_top = 4;
    s.ga.hall_of_fame = 2;
    s.seed = 99;
    s.out_dir = dir(name);
    s.protocol_toml = fitness::protocol_to_toml(small_protocol());
    s.engine = "fake";
    return s;
  }
  RunOutcome run(const RunSpec& s, int threads, const RunHooks& hooks = {}) const {
    Stack stack(threads, s.ga.held_out_trials);
    return run_evolution(s, evaluator_objective(stack.training),
                         evaluator_objective(stack.held_out, sim::Stream::held_out), hooks);
  }
  std::string file(const std::string& name, const char* f) const { return sim::read_file((dir_ / name / f).string()); }
};

TEST_F(EvaluatorRun, SameBytesOnOneAndFourThreads) {
  const RunOutcome one = run(spec("one"), 1);
  run(spec("four"), 4);
  for (const char* f : {"evaluations.jsonl", "best.json", "config.toml"})
    EXPECT_EQ(file("one", f), file("four", f)) << f;
  EXPECT_EQ(without_wall(file("one", "generations.csv")), without_wall(file("four", "generations.csv")));
  // Each evaluation runs 6 + 6 trials; equal genotypes are simulated once per generation.
  EXPECT_LE(one.simulations, 6L * 16 * 12);
  EXPECT_EQ(one.held_out_simulations, 4L * 40);
  EXPECT_EQ(one.hall_of_fame.front().held_out.overall.trials, 40);
}

TEST_F(EvaluatorRun, ResumedOnAnotherThreadCountEqualsUninterrupted) {
  run(spec("straight"), 2);
  int done = 0;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) { ++done; };
  hooks.stop_requested = [&] { return done == 2; };
  EXPECT_FALSE(run(spec("resumed"), 3, hooks).finished);
  RunSpec again = spec("resumed");
  again.resume = true;
  EXPECT_TRUE(run(again, 1).finished);
  for (const char* f : {"evaluations.jsonl", "best.json"}) EXPECT_EQ(file("straight", f), file("resumed", f)) << f;
  EXPECT_EQ(without_wall(file("straight", "generations.csv")), without_wall(file("resumed", "generations.csv")));
}

}  // namespace
}  // namespace swarmtune::ga
