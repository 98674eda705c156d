// irace behind the optimiser interface (ga/optimisers/irace.cpp) on a deterministic test
// function given per instance (no simulator): it stays within the budget, logs every experiment
// as one simulation, answers with its elites inside the box, repeats itself for the same seed,
// and fails with one clear message when R is missing, fails or the budget is too small. The
// runs that need R's irace are skipped, saying so, where it is absent.

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fitness/protocol.h"
#include "ga/irace.h"
#include "ga/optimiser.h"
#include "ga/space.h"
#include "sim/engine.h"

namespace swarmtune::ga {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr std::size_t kInstances = 8;

// Maximum 1 at (0.7, 3), shifted by ±0.02 per instance: a little "noise" that is fixed per
// instance, as a trial is. `calls` counts candidates evaluated.
InstanceObjective quadratic_by_instance(long* calls = nullptr) {
  return [calls](std::span<const fitness::Candidate> candidates, std::size_t instance) {
    std::vector<fitness::Evaluation> out;
    for (const fitness::Candidate& c : candidates) {
      if (calls) ++*calls;
      const double a = (c.theta - 0.7) / 0.5, b = (std::log10(c.rho) - 3.0) / 4.0;
      fitness::Evaluation e;
      e.candidate = c;
      e.overall.fitness = 1.0 - a * a - b * b + 0.02 * (static_cast<double>(instance % 3) - 1.0);
      e.simulations = 1;
      out.push_back(e);
    }
    return out;
  };
}

// The plain objective irace must not use: it fails the test if called.
const Objective kUnused = [](std::span<const fitness::Candidate>, std::uint64_t) -> std::vector<fitness::Evaluation> {
  ADD_FAILURE() << "irace called the all-trials objective";
  return {};
};

OptimiseRequest request(long budget, std::uint64_t seed, long* calls = nullptr) {
  OptimiseRequest r;
  r.budget = budget;
  r.simulations_per_evaluation = 20;  // the protocol's trials: irace charges 1 per experiment
  r.seed = seed;
  r.per_instance = quadratic_by_instance(calls);
  r.instances = kInstances;
  return r;
}

bool have_irace() {
  return std::system(
             "Rscript --vanilla -e 'suppressPackageStartupMessages(library(irace))' "
             ">/dev/null 2>&1") == 0;
}

#define SKIP_WITHOUT_IRACE() \
  if (!have_irace()) GTEST_SKIP() << "Rscript with R's irace is not installed (Debian's r-cran-irace)"

// A folder to point TMPDIR at, so that what irace leaves behind can be seen.
class TmpDir {
 public:
  TmpDir() : path_(fs::temp_directory_path() / ("swarmtune_irace_opt_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
    const char* old = std::getenv("TMPDIR");
    if (old) old_ = old;
    ::setenv("TMPDIR", path_.c_str(), 1);
  }
  ~TmpDir() {
    if (old_.empty()) ::unsetenv("TMPDIR");
    else ::setenv("TMPDIR", old_.c_str(), 1);
    fs::remove_all(path_);
  }
  const fs::path& path() const { return path_; }
  bool empty() const { return fs::is_empty(path_); }

 private:
  fs::path path_;
  std::string old_;
};

TEST(IraceOptimiser, StaysWithinTheBudgetChargingOneSimulationPerExperiment) {
  SKIP_WITHOUT_IRACE();
  TmpDir tmp;
  long calls = 0;
  const OptimiserRun run = make_optimiser("irace").run(kUnused, request(150, 5, &calls));
  EXPECT_LE(run.simulations, 150);
  EXPECT_GT(run.simulations, 100);  // irace spends most of it
  EXPECT_EQ(calls, run.simulations);
  ASSERT_EQ(static_cast<long>(run.log.size()), run.simulations);
  for (std::size_t i = 0; i < run.log.size(); ++i) {
    EXPECT_EQ(run.log[i].phase, "irace");
    EXPECT_EQ(run.log[i].simulations, 1);
    EXPECT_EQ(run.log[i].cumulative, static_cast<long>(i) + 1);
    EXPECT_LT(run.log[i].round, kInstances);  // the instance
  }
  EXPECT_TRUE(tmp.empty()) << "irace left files in " << tmp.path();
}

TEST(IraceOptimiser, AnswersItsElitesInsideTheBoxEachTheMeanOfItsExperimentsSoFar) {
  SKIP_WITHOUT_IRACE();
  const OptimiserRun run = make_optimiser("irace").run(kUnused, request(200, 5));
  ASSERT_GE(run.answers.size(), 2u);  // 200 experiments: more than one iteration
  long previous = 0;
  for (const LogEntry& a : run.answers) {
    EXPECT_GT(a.cumulative, previous);
    previous = a.cumulative;
    EXPECT_GE(a.values[0], 0.0);
    EXPECT_LE(a.values[0], 1.0);
    EXPECT_GE(a.genes[1], 0.0);
    EXPECT_LE(a.genes[1], 9.0);
    EXPECT_DOUBLE_EQ(a.values[1], std::pow(10.0, a.genes[1]));
    double sum = 0.0;
    long count = 0;
    for (const LogEntry& e : run.log)
      if (e.cumulative <= a.cumulative && e.values[0] == a.values[0] && e.genes[1] == a.genes[1]) {
        sum += e.fitness;
        ++count;
      }
    EXPECT_EQ(count, a.simulations);
    ASSERT_GT(count, 0);
    EXPECT_DOUBLE_EQ(a.fitness, sum / static_cast<double>(count));
  }
  EXPECT_EQ(run.answers.back().cumulative, run.simulations);
  // The checkpoints read the answers: none before the first iteration ends, the final elite at
  // the end, never a single lucky experiment.
  EXPECT_EQ(answer_at(run, run.answers.front().cumulative - 1), nullptr);
  EXPECT_EQ(answer_at(run, run.simulations), &run.answers.back());
  // irace is good on a smooth function: its elite is near (0.7, 3).
  EXPECT_NEAR(run.answers.back().values[0], 0.7, 0.15);
  EXPECT_NEAR(run.answers.back().genes[1], 3.0, 1.5);
}

TEST(IraceOptimiser, SameSeedGivesTheSameAnswerBytesAndAnotherSeedAnotherSearch) {
  SKIP_WITHOUT_IRACE();
  const Optimiser irace = make_optimiser("irace");
  const OptimiserRun a = irace.run(kUnused, request(120, 9));
  const OptimiserRun b = irace.run(kUnused, request(120, 9));
  ASSERT_EQ(a.log.size(), b.log.size());
  for (std::size_t i = 0; i < a.log.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.log[i].values[0]), std::bit_cast<std::uint64_t>(b.log[i].values[0]));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.log[i].genes[1]), std::bit_cast<std::uint64_t>(b.log[i].genes[1]));
    EXPECT_EQ(a.log[i].round, b.log[i].round);
  }
  ASSERT_FALSE(a.answers.empty());
  ASSERT_EQ(a.answers.size(), b.answers.size());
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.answers.back().values[0]),
            std::bit_cast<std::uint64_t>(b.answers.back().values[0]));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.answers.back().values[1]),
            std::bit_cast<std::uint64_t>(b.answers.back().values[1]));
  const OptimiserRun c = irace.run(kUnused, request(120, 10));
  EXPECT_NE(a.log.front().values[0], c.log.front().values[0]) << "irace's seed does not follow the request's";
}

TEST(IraceOptimiser, SearchesEveryGeneOfADeclaredSpace) {
  SKIP_WITHOUT_IRACE();
  // A third gene, mean_run_duration on a log scale over [1, 100] s; the objective rewards
  // values near 10 s, so irace has a reason to move it.
  OptimiserOptions o;
  Parameter period;
  period.name = "mean_run_duration";
  period.lo = 1.0;
  period.hi = 100.0;
  period.scale = Scale::log10;
  period.default_value = 10.0;
  o.ga.declared = {period};
  OptimiseRequest r = request(300, 5);
  std::vector<double> seen;
  r.per_instance = [inner = quadratic_by_instance(), &seen](std::span<const fitness::Candidate> candidates,
                                                            std::size_t instance) {
    std::vector<fitness::Evaluation> out = inner(candidates, instance);
    for (fitness::Evaluation& e : out) {
      if (e.candidate.extra.size() != 1 || e.candidate.extra[0].key != "mean_run_duration") {
        ADD_FAILURE() << "a candidate without its mean_run_duration setting";
        continue;
      }
      const double v = e.candidate.extra[0].value;
      seen.push_back(v);
      e.overall.fitness -= std::pow(std::log10(v / 10.0), 2.0);
    }
    return out;
  };
  const OptimiserRun run = make_optimiser("irace", o).run(kUnused, r);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(static_cast<long>(seen.size()), run.simulations);
  const auto [lo, hi] = std::minmax_element(seen.begin(), seen.end());
  EXPECT_GE(*lo, 1.0);
  EXPECT_LE(*hi, 100.0);
  EXPECT_GT(*hi / *lo, 2.0) << "irace did not vary the third gene";
  for (const LogEntry& e : run.log) EXPECT_EQ(e.values.size(), 3u);
  ASSERT_FALSE(run.answers.empty());
  ASSERT_EQ(run.answers.back().values.size(), 3u);
  const double answer = run.answers.back().values[2];
  EXPECT_GE(answer, 1.0);
  EXPECT_LE(answer, 100.0);
  // Its candidate is the one the elite was evaluated as.
  EXPECT_EQ(candidate_of(run.answers.back(), o.ga).extra.at(0).value, answer);
}

TEST(IraceOptimiser, BudgetBelowIracesMinimumIsRefusedNamingBoth) {
  try {
    make_optimiser("irace").run(kUnused, request(95, 1));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("budget = 95"));
    EXPECT_THAT(e.what(), HasSubstr("minimum of 96"));
  }
}

TEST(IraceOptimiser, RequestWithoutPerInstanceObjectiveIsRefused) {
  OptimiseRequest r = request(200, 1);
  r.per_instance = nullptr;
  try {
    make_optimiser("irace").run(kUnused, r);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("run it with swarmtune compare --optimisers irace"));
  }
}

TEST(IraceOptimiser, MissingRscriptIsOneLineNamingTheCommand) {
  OptimiserOptions o;
  o.rscript = "/nonexistent/swarmtune-test-Rscript";
  TmpDir tmp;
  try {
    make_optimiser("irace", o).run(kUnused, request(200, 1));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_THAT(message, HasSubstr("cannot start '/nonexistent/swarmtune-test-Rscript --vanilla"));
    EXPECT_THAT(message, HasSubstr("No such file or directory"));
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_TRUE(tmp.empty()) << "irace left files in " << tmp.path();
}

TEST(IraceOptimiser, FailingRGivesItsExitStatusAndTheTailOfItsOutput) {
  TmpDir tmp;
  const fs::path fake = fs::path(tmp.path().parent_path()) / ("swarmtune_fake_Rscript_" + std::to_string(::getpid()));
  {
    std::ofstream out(fake);
    out << "#!/bin/sh\necho 'Error in library(irace) : there is no package called irace' >&2\nexit 3\n";
  }
  fs::permissions(fake, fs::perms::owner_all);
  OptimiserOptions o;
  o.rscript = fake.string();
  try {
    make_optimiser("irace", o).run(kUnused, request(200, 1));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_THAT(message, HasSubstr(fake.string() + " --vanilla"));
    EXPECT_THAT(message, HasSubstr("exited with status 3"));
    EXPECT_THAT(message, HasSubstr("there is no package called irace"));
    EXPECT_THAT(message, HasSubstr("r-cran-irace"));
  }
  fs::remove(fake);
  EXPECT_TRUE(tmp.empty()) << "irace left files in " << tmp.path();
}

TEST(IraceInstanceObjective, ScoresOneTrialExactlyAsTheTargetRunnerDoes) {
  const fitness::Protocol protocol =
      fitness::load_protocol(std::string(SWARMTUNE_SOURCE_DIR) + "/tests/support/small_protocol.toml");
  const std::vector<IraceInstance> instances = irace_instances(protocol);
  ASSERT_EQ(instances.size(), 4u);  // larger/0, smaller/0, larger/1, smaller/1
  EXPECT_EQ(instances[1].variant, 1u);
  EXPECT_EQ(instances[2].trial, 1);
  const InstanceObjective objective = instance_objective(sim::robot_engine(), protocol, 4);
  const fitness::Candidate candidates[] = {{0.3, 2000.0}, {0.9, 50.0}};
  for (std::size_t k : {0u, 3u}) {
    const std::vector<fitness::Evaluation> e = objective(candidates, k);
    ASSERT_EQ(e.size(), 2u);
    for (std::size_t c = 0; c < 2; ++c) {
      EXPECT_EQ(e[c].simulations, 1);
      const IraceCost cost = instance_cost(sim::robot_engine(), protocol, 4, candidates[c], instances[k]);
      EXPECT_EQ(e[c].overall.fitness, 0.0 - cost.cost) << "instance " << k << " candidate " << c;
    }
  }
  EXPECT_THROW(objective(candidates, 4), std::out_of_range);
}

}  // namespace
}  // namespace swarmtune::ga
