// Optuna's samplers behind the optimiser interface (ga/optimisers/optuna.cpp) on a deterministic
// test function (no simulator): they stay within the budget, search inside the box, find the
// maximum's neighbourhood, repeat themselves for the same seed and not for another, and fail with
// one clear message when the Python cannot run Optuna. Skipped, saying so, where
// /usr/bin/python3 has no Optuna.

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ga/optimiser.h"

namespace swarmtune::ga {
namespace {

using ::testing::HasSubstr;

// Maximum 1 at θ = 0.7, log10 ρ = 3; 4 simulations per evaluation.
Objective quadratic(long* calls = nullptr) {
  return [calls](std::span<const fitness::Candidate> candidates, std::uint64_t) {
    std::vector<fitness::Evaluation> out;
    for (const fitness::Candidate& c : candidates) {
      if (calls) ++*calls;
      const double a = (c.theta - 0.7) / 0.5, b = (std::log10(c.rho) - 3.0) / 4.0;
      fitness::Evaluation e;
      e.candidate = c;
      e.overall.fitness = 1.0 - a * a - b * b;
      e.simulations = 4;
      out.push_back(e);
    }
    return out;
  };
}

OptimiseRequest request(long budget, std::uint64_t seed) {
  OptimiseRequest r;
  r.budget = budget;
  r.simulations_per_evaluation = 4;
  r.seed = seed;
  return r;
}

bool have_optuna() { return std::system("/usr/bin/python3 -c 'import optuna' >/dev/null 2>&1") == 0; }

#define SKIP_WITHOUT_OPTUNA() \
  if (!have_optuna()) GTEST_SKIP() << "/usr/bin/python3 has no Optuna (Debian's python3-optuna)"

TEST(OptunaOptimiser, StaysWithinTheBudgetInsideTheBoxAndFindsTheMaximumsNeighbourhood) {
  SKIP_WITHOUT_OPTUNA();
  for (const char* name : {"optuna-tpe", "optuna-cmaes"}) {
    long calls = 0;
    const OptimiserRun run = make_optimiser(name).run(quadratic(&calls), request(242, 3));
    EXPECT_EQ(run.log.size(), 60u) << name;  // 60 evaluations of 4 fit in 242, the 61st does not
    EXPECT_EQ(calls, 60) << name;
    EXPECT_EQ(run.simulations, 240) << name;
    for (const LogEntry& e : run.log) {
      EXPECT_EQ(e.phase, name);
      EXPECT_GE(e.values[0], 0.0);
      EXPECT_LE(e.values[0], 1.0);
      EXPECT_GE(e.genes[1], 0.0);
      EXPECT_LE(e.genes[1], 9.0);
      EXPECT_EQ(e.round, 0u);  // crn: every evaluation on the first round
    }
    ASSERT_TRUE(run.best) << name;
    EXPECT_GT(run.log[*run.best].fitness, 0.9) << name;  // random search over the box averages ~0.4
    EXPECT_THAT(run.stops.back(), HasSubstr("budget spent after 60 evaluations")) << name;
  }
}

TEST(OptunaOptimiser, SameSeedGivesTheSameLogAndAnotherSeedAnotherSearch) {
  SKIP_WITHOUT_OPTUNA();
  for (const char* name : {"optuna-tpe", "optuna-cmaes"}) {
    const Optimiser o = make_optimiser(name);
    const OptimiserRun a = o.run(quadratic(), request(80, 5));
    const OptimiserRun b = o.run(quadratic(), request(80, 5));
    const OptimiserRun c = o.run(quadratic(), request(80, 6));
    ASSERT_EQ(a.log.size(), b.log.size());
    bool same = true, other = false;
    for (std::size_t i = 0; i < a.log.size(); ++i) {
      same = same && a.log[i].values[0] == b.log[i].values[0] && a.log[i].genes[1] == b.log[i].genes[1];
      other = other || a.log[i].values[0] != c.log[i].values[0];
    }
    EXPECT_TRUE(same) << name;
    EXPECT_TRUE(other) << name;
  }
}

TEST(OptunaOptimiser, FreshNoiseUsesANewRoundPerEvaluation) {
  SKIP_WITHOUT_OPTUNA();
  OptimiserOptions options;
  options.rounds = RoundPolicy::fresh;
  const OptimiserRun run = make_optimiser("optuna-tpe", options).run(quadratic(), request(40, 1));
  ASSERT_EQ(run.log.size(), 10u);
  for (std::size_t i = 0; i < run.log.size(); ++i) EXPECT_EQ(run.log[i].round, i);
}

TEST(OptunaOptimiser, APythonThatCannotRunOptunaIsOneErrorNamingTheCommand) {
  OptimiserOptions options;
  options.python = "/nonexistent/python3";
  try {
    make_optimiser("optuna-tpe", options).run(quadratic(), request(40, 1));
    FAIL() << "a missing interpreter must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("optuna: cannot start '/nonexistent/python3 "));
    EXPECT_THAT(e.what(), HasSubstr("python3-optuna"));
  }
  options.python = "/bin/false";  // starts, then fails at once
  try {
    make_optimiser("optuna-cmaes", options).run(quadratic(), request(40, 1));
    FAIL() << "a failing interpreter must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("optuna: '/bin/false "));
    EXPECT_THAT(e.what(), HasSubstr("exited with status 1 before the budget was spent"));
  }
}

}  // namespace
}  // namespace swarmtune::ga
