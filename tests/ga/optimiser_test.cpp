// The optimiser interface on deterministic test functions (no simulator): local NLopt
// algorithms converge, no optimiser ever exceeds its budget, the same seed repeats the same
// log, and errors reach the caller with their own messages.

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ga/landscape.h"
#include "ga/optimisers/driver.h"
#include "ga/optimisers/nlopt.h"
#include "ga/optimisers/pagmo.h"
#include "tests/ga/fake_objective.h"
#include "ga/optimiser.h"

namespace swarmtune::ga {
namespace {

using ::testing::HasSubstr;

constexpr double kThetaStar = 0.7;
constexpr double kGeneStar = 3.0;  // log10 ρ at the optimum

// A smooth concave quadratic in (θ, log10 ρ), maximum 1 at (0.7, 3); the scales make both genes
// matter over their ranges.
double quadratic(double theta, double gene) {
  const double a = (theta - kThetaStar) / 0.5, b = (gene - kGeneStar) / 4.0;
  return 1.0 - a * a - b * b;
}

// One simulation per candidate, deterministic; `calls` counts candidates evaluated.
Objective test_objective(long* calls = nullptr, long simulations = 1) {
  return [calls, simulations](std::span<const fitness::Candidate> candidates, std::uint64_t) {
    std::vector<fitness::Evaluation> out;
    for (const fitness::Candidate& c : candidates) {
      if (calls) ++*calls;
      fitness::Evaluation e;
      e.candidate = c;
      e.overall.fitness = quadratic(c.theta, std::log10(c.rho));
      e.simulations = simulations;
      out.push_back(e);
    }
    return out;
  };
}

// Two plateaus, 0.5 for θ > 0.3 and 0.2 below: flat almost everywhere, like the fitness of a
// finite trial set. One simulation per candidate.
Objective plateau_objective() {
  return [](std::span<const fitness::Candidate> candidates, std::uint64_t) {
    std::vector<fitness::Evaluation> out(candidates.size());
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      out[i].candidate = candidates[i];
      out[i].overall.fitness = candidates[i].theta > 0.3 ? 0.5 : 0.2;
      out[i].simulations = 1;
    }
    return out;
  };
}

// Every optimiser that runs on a plain Objective: all but irace, which races over single trials
// through OptimiseRequest::per_instance, needs R and at least 96 experiments
// (tests/ga/irace_optimiser_test.cpp).
// The in-process optimisers. The child-process tuners (irace in R, Optuna in Python) have tests of
// their own at budgets they can afford (irace_optimiser_test.cpp, optuna_optimiser_test.cpp):
// Optuna's TPE, whose cost per trial grows with the trials before it, took two minutes alone at
// this file's 1500 evaluations.
std::vector<std::string> plain_optimisers() {
  std::vector<std::string> names;
  for (const std::string& name : optimiser_names())
    if (name != "irace" && !name.starts_with("optuna-")) names.push_back(name);
  return names;
}

OptimiserOptions small_ga() {
  OptimiserOptions o;
  o.ga.population = 12;
  return o;
}

TEST(Optimiser, EveryLocalAlgorithmConvergesOnAQuadratic) {
  for (const std::string& name : nlopt_algorithm_names()) {
    if (!is_local_algorithm(name)) continue;
    OptimiserOptions fine;  // a smooth function: resolve finer than the noisy default
    fine.xtol_theta = fine.xtol_log_rho = 1e-7;
    const Optimiser opt = make_optimiser(name, fine);
    OptimiseRequest request;
    request.budget = 400;
    request.start = Genotype{{0.2, 7.0}};
    const OptimiserRun run = opt.run(test_objective(), request);
    ASSERT_TRUE(run.best) << name;
    const LogEntry& best = run.log[*run.best];
    EXPECT_NEAR(best.values[0], kThetaStar, 1e-3) << name;
    EXPECT_NEAR(best.genes[1], kGeneStar, 1e-2) << name;
    EXPECT_NEAR(best.fitness, 1.0, 1e-6) << name;
  }
}

TEST(Optimiser, LocalAlgorithmRestartsOnceItsXResolutionIsReached) {
  // On a flat function every local method collapses onto its start's plateau; with the default
  // x-resolution it stops there and restarts elsewhere instead of evaluating one point for ever.
  const Objective flat = plateau_objective();
  OptimiseRequest request;
  request.budget = 300;
  for (const std::string& name : nlopt_algorithm_names()) {
    if (!is_local_algorithm(name)) continue;
    const OptimiserRun run = make_optimiser(name).run(flat, request);
    EXPECT_GE(run.stops.size(), 3u) << name << ": expected restarts";
    EXPECT_EQ(run.simulations, 300) << name;
  }
}

TEST(Optimiser, GlobalAlgorithmsAndTheGaGetCloseOnAQuadratic) {
  for (const std::string& name : plain_optimisers()) {
    if (is_local_algorithm(name)) continue;
    OptimiseRequest request;
    request.budget = 1500;
    request.seed = 3;
    const OptimiserRun run = make_optimiser(name, small_ga()).run(test_objective(), request);
    ASSERT_TRUE(run.best) << name;
    EXPECT_GT(run.log[*run.best].fitness, 0.97) << name;
  }
}

TEST(Optimiser, NeverExceedsTheBudgetInSimulations) {
  // Budgets that are not multiples of the cost, and one smaller than a GA generation.
  for (const std::string& name : plain_optimisers()) {
    for (const long budget : {7L, 37L, 101L}) {
      for (const long cost : {1L, 3L}) {
        long calls = 0;
        OptimiseRequest request;
        request.budget = budget;
        request.simulations_per_evaluation = cost;
        const OptimiserRun run = make_optimiser(name, small_ga()).run(test_objective(&calls, cost), request);
        EXPECT_LE(run.simulations, budget) << name;
        EXPECT_EQ(calls * cost, run.simulations) << name;
        // And it uses what fits: every optimiser spends the budget to the last whole evaluation.
        EXPECT_EQ(run.simulations, (budget / cost) * cost) << name << " budget " << budget;
        ASSERT_FALSE(run.log.empty());
        EXPECT_EQ(run.log.back().cumulative, run.simulations);
      }
    }
  }
}

TEST(Optimiser, LogsEveryEvaluationWithCumulativeSimulations) {
  OptimiseRequest request;
  request.budget = 30;
  request.simulations_per_evaluation = 2;
  const OptimiserRun run = make_optimiser("LN_SBPLX").run(test_objective(nullptr, 2), request);
  ASSERT_EQ(run.log.size(), 15u);
  long sum = 0;
  for (const LogEntry& e : run.log) {
    sum += e.simulations;
    EXPECT_EQ(e.cumulative, sum);
    EXPECT_DOUBLE_EQ(e.values[1], std::pow(10.0, e.genes[1]));
    EXPECT_DOUBLE_EQ(e.fitness, quadratic(e.values[0], e.genes[1]));
    EXPECT_EQ(e.phase, "LN_SBPLX");
  }
}

TEST(Optimiser, SameSeedRepeatsTheSameLog) {
  for (const std::string& name : plain_optimisers()) {
    OptimiseRequest request;
    request.budget = 120;
    request.seed = 11;
    const Optimiser opt = make_optimiser(name, small_ga());
    const OptimiserRun a = opt.run(test_objective(), request);
    const OptimiserRun b = opt.run(test_objective(), request);
    ASSERT_EQ(a.log.size(), b.log.size()) << name;
    for (std::size_t i = 0; i < a.log.size(); ++i) {
      EXPECT_EQ(a.log[i].values[0], b.log[i].values[0]) << name << " entry " << i;
      EXPECT_EQ(a.log[i].genes[1], b.log[i].genes[1]) << name << " entry " << i;
      EXPECT_EQ(a.log[i].round, b.log[i].round) << name;
    }
  }
}

TEST(Optimiser, StochasticAlgorithmsDependOnTheSeed) {
  for (const std::string name : {"ga", "GN_CRS2_LM", "GN_ESCH", "GN_ISRES", "cmaes", "xnes"}) {
    OptimiseRequest request;
    request.budget = 100;
    request.seed = 1;
    const Optimiser opt = make_optimiser(name, small_ga());
    const OptimiserRun a = opt.run(test_objective(), request);
    request.seed = 2;
    const OptimiserRun b = opt.run(test_objective(), request);
    bool differ = false;
    for (std::size_t i = 0; i < std::min(a.log.size(), b.log.size()); ++i)
      differ = differ || a.log[i].values[0] != b.log[i].values[0];
    EXPECT_TRUE(differ) << name;
  }
}

TEST(Optimiser, UnknownNameListsTheValidOnes) {
  try {
    make_optimiser("LN_PRAXISS");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_THAT(message, HasSubstr("LN_PRAXISS"));
    for (const std::string& name : optimiser_names()) EXPECT_THAT(message, HasSubstr(name));
  }
}

TEST(Optimiser, ObjectiveExceptionReachesTheCallerWithItsOwnMessage) {
  for (const std::string& name : plain_optimisers()) {
    long calls = 0;
    const Objective inner = test_objective();
    const Objective throwing = [&](std::span<const fitness::Candidate> c, std::uint64_t round) {
      if (++calls > 5) throw std::runtime_error("simulator exploded at call 6");
      return inner(c, round);
    };
    OptimiseRequest request;
    request.budget = 200;
    try {
      OptimiserOptions o = small_ga();
      o.ga.population = 4;
      o.ga.reevaluate_top = 4;
      o.ga.hall_of_fame = 4;
      make_optimiser(name, o).run(throwing, request);
      FAIL() << name << ": no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "simulator exploded at call 6") << name;
    }
  }
}

TEST(Optimiser, ObjectiveOverspendingItsDeclaredCostIsRejected) {
  OptimiseRequest request;
  request.budget = 100;
  request.simulations_per_evaluation = 1;
  EXPECT_THROW(make_optimiser("LN_SBPLX").run(test_objective(nullptr, 2), request), std::logic_error);
}

TEST(Optimiser, GaThenNloptSplitsTheBudget) {
  OptimiserOptions o = small_ga();
  o.ga_fraction = 0.5;
  OptimiseRequest request;
  request.budget = 100;
  const OptimiserRun run = make_optimiser("ga+LN_BOBYQA", o).run(test_objective(), request);
  long ga = 0, nlopt = 0;
  for (const LogEntry& e : run.log) (e.phase == "ga" ? ga : nlopt) += e.simulations;
  EXPECT_EQ(ga, 50);
  EXPECT_EQ(nlopt, 50);
  // NLopt starts at the GA's best: its first point is the best of the GA phase.
  std::size_t first_nlopt = 0;
  while (run.log[first_nlopt].phase == "ga") ++first_nlopt;
  const auto ga_best = best_in_prefix(run.log, first_nlopt);
  ASSERT_TRUE(ga_best);
  EXPECT_EQ(run.log[first_nlopt].values[0], run.log[*ga_best].values[0]);
  EXPECT_EQ(run.log[first_nlopt].genes[1], run.log[*ga_best].genes[1]);
}

TEST(Optimiser, BestAtACheckpointOnlySeesEvaluationsWithinIt) {
  std::vector<LogEntry> log(4);
  const double fitness[] = {0.1, 0.5, 0.3, 0.9};
  for (std::size_t i = 0; i < 4; ++i) {
    log[i].fitness = fitness[i];
    log[i].simulations = 10;
    log[i].cumulative = 10 * static_cast<long>(i + 1);
  }
  EXPECT_FALSE(best_at(log, 9));
  EXPECT_EQ(best_at(log, 10), 0u);
  EXPECT_EQ(best_at(log, 35), 1u);
  EXPECT_EQ(best_at(log, 40), 3u);
}

TEST(Optimiser, FreshRoundsDifferPerCallAndCrnRoundsDoNot) {
  OptimiserOptions o;
  OptimiseRequest request;
  request.budget = 10;
  request.round_base = 5;
  o.rounds = RoundPolicy::fresh;
  const OptimiserRun fresh = make_optimiser("LN_NELDERMEAD", o).run(test_objective(), request);
  for (std::size_t i = 0; i < fresh.log.size(); ++i) EXPECT_EQ(fresh.log[i].round, 5 + i);
  o.rounds = RoundPolicy::fixed;
  const OptimiserRun crn = make_optimiser("LN_NELDERMEAD", o).run(test_objective(), request);
  for (const LogEntry& e : crn.log) EXPECT_EQ(e.round, 5u);
}

TEST(PagmoOptimiser, CmaesAndXnesFindTheQuadraticsMaximumFromAFarStart) {
  for (const std::string& name : pagmo_algorithm_names()) {
    OptimiseRequest request;
    request.budget = 600;
    request.seed = 4;
    request.start = Genotype{{0.1, 8.0}};
    const OptimiserRun run = make_optimiser(name).run(test_objective(), request);
    ASSERT_TRUE(run.best) << name;
    const LogEntry& best = run.log[*run.best];
    EXPECT_NEAR(best.values[0], kThetaStar, 0.02) << name;
    EXPECT_NEAR(best.genes[1], kGeneStar, 0.1) << name;
    // The first evaluation is the start; the best is far better than it.
    EXPECT_DOUBLE_EQ(run.log.front().values[0], 0.1) << name;
    EXPECT_DOUBLE_EQ(run.log.front().genes[1], 8.0) << name;
    EXPECT_GT(best.fitness, quadratic(0.1, 8.0) + 0.9) << name;
  }
}

// compare gives every optimiser of a repeat the same seed: cmaes and xnes must still be
// independent runs, not the same initial population drawn twice.
TEST(PagmoOptimiser, CmaesAndXnesGivenOneSeedStartFromDifferentPoints) {
  OptimiseRequest request;
  request.budget = 20;
  request.seed = 7;
  const OptimiserRun cmaes = make_optimiser("cmaes").run(test_objective(), request);
  const OptimiserRun xnes = make_optimiser("xnes").run(test_objective(), request);
  ASSERT_GE(cmaes.log.size(), 4u);
  ASSERT_GE(xnes.log.size(), 4u);
  int same = 0;
  for (std::size_t i = 0; i < 4; ++i)
    same += cmaes.log[i].values[0] == xnes.log[i].values[0] && cmaes.log[i].genes[1] == xnes.log[i].genes[1];
  EXPECT_EQ(same, 0) << "the first four evaluations of cmaes and xnes coincide";
}

TEST(PagmoOptimiser, OneRunSpendsTheWholeBudgetOnAPlateauAndOnNoise) {
  // The surface of a finite trial set under common random numbers is piecewise constant. On such
  // a plateau pagmo 2.18's cmaes with its default tolerances (ftol = xtol = 1e-6) stops within a
  // few generations (measured: this test fails with them, 24 of 200 simulations spent); the
  // adapter sets both to 0, so one run, never
  // restarted, spends the whole budget — there, and on a noisy objective with fresh rounds,
  // where it still climbs the noisy peak.
  const Objective plateau = plateau_objective();
  OptimiserOptions o;
  o.restart = false;
  for (const std::string& name : pagmo_algorithm_names()) {
    OptimiseRequest request;
    request.budget = 200;
    const OptimiserRun flat = make_optimiser(name, o).run(plateau, request);
    EXPECT_EQ(flat.simulations, 200) << name;
    ASSERT_EQ(flat.stops.size(), 1u) << name;
    EXPECT_THAT(flat.stops.front(), HasSubstr("budget spent")) << name;

    o.rounds = RoundPolicy::fresh;
    request.budget = 20 * 300;
    request.simulations_per_evaluation = 20;
    const OptimiserRun noisy = make_optimiser(name, o).run(testing::fake_objective(20), request);
    o.rounds = RoundPolicy::fixed;
    EXPECT_EQ(noisy.simulations, request.budget) << name;
    ASSERT_EQ(noisy.stops.size(), 1u) << name;
    EXPECT_THAT(noisy.stops.front(), HasSubstr("budget spent")) << name;
    ASSERT_TRUE(noisy.best) << name;
    EXPECT_GT(testing::fake_quality(noisy.log[*noisy.best].values[0], noisy.log[*noisy.best].values[1]), 0.8) << name;
  }
}

TEST(PagmoOptimiser, FreshRoundsFollowTheGenerationAndCrnRoundsDoNot) {
  OptimiserOptions o;
  o.es_population = 6;
  OptimiseRequest request;
  request.budget = 30;  // the initial population (generation 0) and four generations
  request.round_base = 7;
  for (const std::string& name : pagmo_algorithm_names()) {
    o.rounds = RoundPolicy::fresh;
    const OptimiserRun fresh = make_optimiser(name, o).run(test_objective(), request);
    ASSERT_EQ(fresh.log.size(), 30u) << name;
    for (std::size_t i = 0; i < fresh.log.size(); ++i) EXPECT_EQ(fresh.log[i].round, 7 + i / 6) << name << " " << i;
    o.rounds = RoundPolicy::fixed;
    const OptimiserRun crn = make_optimiser(name, o).run(test_objective(), request);
    for (const LogEntry& e : crn.log) EXPECT_EQ(e.round, 7u) << name;
  }
}

TEST(PagmoOptimiser, InvalidEvaluationsRankBelowEveryValidOne) {
  // Invalid (NaN) wherever θ < 0.5; the quadratic's maximum (θ = 0.7) lies in the valid half.
  const Objective inner = test_objective();
  const Objective half = [&inner](std::span<const fitness::Candidate> c, std::uint64_t round) {
    std::vector<fitness::Evaluation> out = inner(c, round);
    for (fitness::Evaluation& e : out)
      if (e.candidate.theta < 0.5) {
        e.valid = false;
        e.overall.fitness = std::nan("");
      }
    return out;
  };
  for (const std::string& name : pagmo_algorithm_names()) {
    OptimiseRequest request;
    request.budget = 300;
    request.start = Genotype{{0.2, 3.0}};
    const OptimiserRun run = make_optimiser(name).run(half, request);
    ASSERT_TRUE(run.best) << name;
    EXPECT_GE(run.log[*run.best].values[0], 0.5) << name;
    EXPECT_NEAR(run.log[*run.best].values[0], kThetaStar, 0.05) << name;
  }
}

TEST(PagmoOptimiser, BadPopulationOrStepIsRejectedNamingTheField) {
  const auto error_of = [](const OptimiserOptions& o) -> std::string {
    try {
      make_optimiser("cmaes", o);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  OptimiserOptions o;
  o.es_population = 3;
  EXPECT_THAT(error_of(o), HasSubstr("es_population = 3"));
  o.es_population = 0;
  o.es_sigma0 = 1.5;
  EXPECT_THAT(error_of(o), HasSubstr("es_sigma0 = 1.5"));
}

TEST(Landscape, AxisParsesAndRejectsWithTheFlag) {
  const GridAxis axis = parse_axis("0:9:37", "--log-rho");
  EXPECT_EQ(axis.points, 37);
  EXPECT_DOUBLE_EQ(axis.value(0), 0.0);
  EXPECT_DOUBLE_EQ(axis.value(36), 9.0);
  EXPECT_DOUBLE_EQ(axis.value(4), 1.0);
  try {
    parse_axis("0:1", "--theta");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("--theta"));
    EXPECT_THAT(e.what(), HasSubstr("FROM:TO:POINTS"));
  }
  EXPECT_THROW(parse_axis("1:0:5", "--theta"), std::invalid_argument);
  EXPECT_THROW(parse_axis("0:1:x", "--theta"), std::invalid_argument);
}

// A tuner's temporary folder left by a run that died without unwinding (SIGTERM, kill -9) is
// removed by the next one; a live process's folder is not.
TEST(TempDir, AFolderLeftByAProcessThatIsGoneIsRemovedByTheNextOne) {
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("swarmtune_tempdir_test_" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  const char* before = std::getenv("TMPDIR");
  const std::string saved = before ? before : "";
  ::setenv("TMPDIR", tmp.c_str(), 1);
  const pid_t gone = ::fork();  // a pid whose process has exited and been reaped
  if (gone == 0) ::_exit(0);
  ASSERT_GT(gone, 0);
  ::waitpid(gone, nullptr, 0);
  const fs::path orphan = tmp / ("swarmtune-optuna-" + std::to_string(gone) + "-abcdef");
  const fs::path alive = tmp / ("swarmtune-optuna-" + std::to_string(::getppid()) + "-abcdef");
  fs::create_directories(orphan / "inside");
  fs::create_directories(alive);
  {
    const driver::TempDir made("optuna");
    EXPECT_TRUE(fs::exists(made.path()));
    EXPECT_THAT(made.path().filename().string(),
                ::testing::StartsWith("swarmtune-optuna-" + std::to_string(::getpid()) + "-"));
    EXPECT_FALSE(fs::exists(orphan));
    EXPECT_TRUE(fs::exists(alive));
  }
  if (before) ::setenv("TMPDIR", saved.c_str(), 1);
  else ::unsetenv("TMPDIR");
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace swarmtune::ga
