#include "fitness/fitness.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sim/rng.h"

namespace swarmtune::fitness {
namespace {

TrialRecord chose(int resource, double start, double duration, bool target, double T = 3600) {
  TrialRecord r;
  r.chosen = resource;
  r.start = start;
  r.duration = duration;
  r.target = target;
  r.run_duration = T;
  return r;
}

TrialRecord none(double T = 3600) {
  TrialRecord r;
  r.run_duration = T;
  return r;
}

TEST(PaperFitness, MatchesHandComputation) {
  // 4 trials, 3 chose: s = (360 + 720 + 1080)/3 = 720, d = (3240 + 2880 + 1800)/3 = 2640,
  // c = 2/3, n = 3/4. fitness = 0.75 · (1 − 720/3600) · (2640/3600) · (2/3) = 0.29333...
  const std::vector<TrialRecord> trials = {chose(0, 360, 3240, true), chose(1, 720, 2880, false), none(),
                                           chose(0, 1080, 1800, true)};
  const FitnessSummary f = paper_fitness(trials);
  EXPECT_EQ(f.trials, 4);
  EXPECT_EQ(f.choices, 3);
  EXPECT_DOUBLE_EQ(f.n, 0.75);
  EXPECT_DOUBLE_EQ(f.s, 720.0);
  EXPECT_DOUBLE_EQ(f.d, 2640.0);
  EXPECT_DOUBLE_EQ(f.c, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(f.T, 3600.0);
  EXPECT_DOUBLE_EQ(f.fitness, 0.75 * 0.8 * (2640.0 / 3600.0) * (2.0 / 3.0));
  EXPECT_LE(f.ci_low, f.fitness);
  EXPECT_GE(f.ci_high, f.fitness);
  EXPECT_LT(f.ci_low, f.ci_high);
}

TEST(PaperFitness, NoChoiceGivesZero) {
  const std::vector<TrialRecord> trials(5, none());
  const FitnessSummary f = paper_fitness(trials);
  EXPECT_EQ(f.fitness, 0.0);
  EXPECT_EQ(f.n, 0.0);
  EXPECT_EQ(f.s, 0.0);
  EXPECT_EQ(f.d, 0.0);
  EXPECT_EQ(f.c, 0.0);
  EXPECT_EQ(f.trials, 5);
  EXPECT_EQ(f.choices, 0);
  EXPECT_EQ(f.ci_low, 0.0);
  EXPECT_EQ(f.ci_high, 0.0);
}

TEST(PaperFitness, NoTrialsGivesZero) {
  const FitnessSummary f = paper_fitness({});
  EXPECT_EQ(f.fitness, 0.0);
  EXPECT_EQ(f.trials, 0);
}

TEST(PaperFitness, OnlyWrongChoicesGiveZero) {
  const std::vector<TrialRecord> trials = {chose(1, 0, 3600, false), chose(1, 100, 3500, false)};
  const FitnessSummary f = paper_fitness(trials);
  EXPECT_EQ(f.n, 1.0);
  EXPECT_EQ(f.c, 0.0);
  EXPECT_EQ(f.fitness, 0.0);
}

TEST(PaperFitness, ImmediateLastingTargetChoiceInEveryTrialGivesOne) {
  const std::vector<TrialRecord> trials(10, chose(0, 0, 3600, true));
  const FitnessSummary f = paper_fitness(trials);
  EXPECT_DOUBLE_EQ(f.fitness, 1.0);
  // Every trial identical: no spread, the interval collapses onto the fitness.
  EXPECT_DOUBLE_EQ(f.ci_low, 1.0);
  EXPECT_DOUBLE_EQ(f.ci_high, 1.0);
}

TEST(PaperFitness, IntervalNarrowsWithMoreTrialsOfTheSameMix) {
  std::vector<TrialRecord> few = {chose(0, 300, 3000, true), chose(1, 600, 2000, false), none(),
                                  chose(0, 900, 2700, true)};
  std::vector<TrialRecord> many;
  for (int k = 0; k < 25; ++k) many.insert(many.end(), few.begin(), few.end());
  const FitnessSummary a = paper_fitness(few);
  const FitnessSummary b = paper_fitness(many);
  EXPECT_DOUBLE_EQ(a.fitness, b.fitness);
  EXPECT_LT(b.ci_high - b.ci_low, a.ci_high - a.ci_low);
  EXPECT_GT(b.ci_low, 0.0);
}

TEST(PaperFitness, DeltaMethodIntervalMatchesSpreadOfResampledFitness) {
  // The half-width should be ≈ 1.96 × the standard deviation of the fitness over resampled trial
  // sets. Draw 400 sets of 100 trials from the same Bernoulli-style model and compare.
  sim::Rng rng(42);
  const auto draw = [&] {
    std::vector<TrialRecord> trials;
    for (int k = 0; k < 100; ++k) {
      if (rng.bernoulli(0.2)) {
        trials.push_back(none());
      } else {
        const double s = rng.uniform(0, 1200);
        trials.push_back(chose(0, s, rng.uniform(0.5, 1.0) * (3600 - s), rng.bernoulli(0.8)));
      }
    }
    return trials;
  };
  double sum = 0, sum_sq = 0, half = 0;
  const int sets = 400;
  for (int k = 0; k < sets; ++k) {
    const FitnessSummary f = paper_fitness(draw());
    sum += f.fitness;
    sum_sq += f.fitness * f.fitness;
    half += (f.ci_high - f.ci_low) / 2 / sets;
  }
  const double mean = sum / sets;
  const double sd = std::sqrt(sum_sq / sets - mean * mean);
  EXPECT_NEAR(half / (1.96 * sd), 1.0, 0.15);  // the delta method within 15% at m = 100
}

}  // namespace
}  // namespace swarmtune::fitness
