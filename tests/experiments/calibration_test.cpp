// The calibration loss (experiments/paper/calibration.h, docs/calibration.md): its terms are the
// documented tolerances, it can fail (a deliberately wrong reading scores worse), and it is the
// same at any thread count.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "experiments/paper/calibration.h"
#include "sim/readings.h"
#include "sim/scenario.h"

namespace swarmtune::paper {
namespace {

using ::testing::HasSubstr;

// A shipped scenario on the present readings, as fit-sim takes them (its search starts there).
sim::Scenario shipped(const std::string& name, double duration) {
  sim::Scenario s = sim::load_scenario(std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/scenarios/" + name + ".toml");
  sim::apply_readings(s, "present");
  s.duration = duration;
  return s;
}

CalibrationSetup small_setup(double duration) {
  CalibrationSetup setup;
  setup.capacity10 = shipped("table1_010", duration);
  setup.capacity20 = shipped("table1_020", duration);
  setup.fig4a = shipped("fig4ab", duration);
  setup.inset = shipped("table1_010", duration);
  setup.fig5 = shipped("fig5", duration);
  return setup;
}

const TargetTerm& term(const CalibrationPoint& p, const std::string& name) {
  for (const TargetTerm& t : p.terms)
    if (t.name == name) return t;
  throw std::runtime_error("no term " + name);
}

CalibrationMeasures all_met() {
  CalibrationMeasures m;
  m.capacity_target = 10.0;
  m.capacity_small = 8.0;
  m.capacity_20 = 20.0;
  m.fig4b_share = 34.0 / 35.0;
  m.discriminated_shares = {0.7, 0.65};
  m.random_shares = {0.5, 0.45, 0.58};
  m.fig5b_median = 700.0;
  return m;
}

TEST(CalibrationLoss, EveryTargetMetIsZeroAndEachMissIsInItsOwnUnit) {
  const CalibrationSetup setup;
  const CalibrationPoint met = score_measures(setup, all_met());
  ASSERT_EQ(met.terms.size(), 10u);
  EXPECT_EQ(met.loss, 0.0);

  CalibrationMeasures m = all_met();
  m.capacity_target = 9.0;      // 0.5 robot short of 9.5: one unit
  m.capacity_small = 10.0;      // the small resource hosts everyone: two units over 9.0
  m.fig4b_share = 29.0 / 35.0;  // 4 trials short of 33/35
  m.discriminated_shares = {0.51, 0.65};
  m.random_shares = {0.5, 0.75, 0.58};
  m.fig5b_median = 1440.0;  // twice 720 s: ln 2 against the tolerance ln 1.5
  const CalibrationPoint p = score_measures(setup, m);
  EXPECT_DOUBLE_EQ(term(p, "capacity_target").error, 1.0);
  EXPECT_DOUBLE_EQ(term(p, "capacity_small").error, 2.0);
  EXPECT_DOUBLE_EQ(term(p, "capacity_20").error, 0.0);
  EXPECT_NEAR(term(p, "fig4b").error, (4.0 / 35.0) / 0.1, 1e-12);
  EXPECT_NEAR(term(p, "inset_0.73").error, 1.0, 1e-12);
  EXPECT_EQ(term(p, "inset_1.73").error, 0.0);
  EXPECT_NEAR(term(p, "inset_1.1").error, 1.5, 1e-12);
  EXPECT_NEAR(term(p, "fig5b").error, (std::log(2.0) - std::log(1.5)) / std::log(1.5), 1e-12);
  double sum = 0.0;
  for (const TargetTerm& t : p.terms) sum += t.error * t.error;
  EXPECT_DOUBLE_EQ(p.loss, sum);

  m = all_met();
  m.fig5b_median = std::numeric_limits<double>::infinity();  // never adapted: the censored maximum
  m.fig5b_never = 3300.0;
  EXPECT_NEAR(term(score_measures(setup, m), "fig5b").error, (std::log(3300.0 / 720.0) - std::log(1.5)) / std::log(1.5),
              1e-12);
  m.fig5b_median = 100.0;  // far too fast counts as well as too slow
  EXPECT_GT(term(score_measures(setup, m), "fig5b").error, 0.0);
}

TEST(CalibrationLoss, ADeliberatelyWrongReadingScoresWorse) {
  // Avoidance only at about 3 mm instead of 10 cm: robots crowd so closely that the 0.2 m
  // resource hosts the whole group, which the paper says it cannot.
  const CalibrationSetup setup = small_setup(1800.0);
  const CalibrationCounts counts{.capacity_runs = 3, .fig4b_trials = 1, .inset_trials = 1, .fig5b_trials = 1};
  const fitness::Candidate present{1.0, 600.0, {}};
  const fitness::Candidate wrong{1.0, 600.0, {{"ir_threshold", 3000.0}}};
  const std::vector<fitness::Candidate> both = {present, wrong};
  const std::vector<CalibrationPoint> p = score_candidates(setup, counts, both, 7, sim::Stream::trial, 0, 1);
  ASSERT_TRUE(p[0].valid) << p[0].error;
  ASSERT_TRUE(p[1].valid) << p[1].error;
  EXPECT_GT(term(p[1], "capacity_small").measure, term(p[0], "capacity_small").measure);
  EXPECT_GT(term(p[1], "capacity_small").error, 0.0);
  // ... and the loss carries it: the same candidate with the small resource's measure put
  // back to the present reading's scores less.
  CalibrationMeasures m = all_met();
  m.capacity_small = term(p[1], "capacity_small").measure;
  const double wrong_loss = score_measures(setup, m).loss;
  m.capacity_small = term(p[0], "capacity_small").measure;
  EXPECT_GT(wrong_loss, score_measures(setup, m).loss);
  // c_ref is measured on the crowded target, per candidate.
  EXPECT_GT(p[0].c_ref, 5.0);
  EXPECT_NE(p[0].c_ref, p[1].c_ref);
  EXPECT_EQ(p[0].simulations, 9 + 1 + 1 + 5);
}

TEST(CalibrationLoss, TheSameAtAnyThreadCountAndInvalidReadingsAreNamed) {
  const CalibrationSetup setup = small_setup(600.0);
  const CalibrationCounts counts{.capacity_runs = 2, .fig4b_trials = 2, .inset_trials = 2, .fig5b_trials = 2};
  const std::vector<fitness::Candidate> candidates = {
      {1.0, 50.0, {{"count_range", 0.02}, {"leave_per_second", 1.0}}},
      {1.0, 1e4, {}},
      {1.0, 600.0, {{"count_range", 0.5}}},  // beyond the IR range
  };
  const auto one = score_candidates(setup, counts, candidates, 3, sim::Stream::trial, 2, 1);
  const auto two = score_candidates(setup, counts, candidates, 3, sim::Stream::trial, 2, 2);
  for (std::size_t c = 0; c < 2; ++c) {
    ASSERT_TRUE(one[c].valid) << one[c].error;
    EXPECT_EQ(point_json(candidates[c], one[c]).dump(), point_json(candidates[c], two[c]).dump());
  }
  EXPECT_FALSE(one[2].valid);
  EXPECT_THAT(one[2].error, HasSubstr("controller.count_range = 0.5"));
  const fitness::Evaluation e = to_evaluation(candidates[0], one[0]);
  EXPECT_EQ(e.overall.fitness, -one[0].loss);
  // Another round draws other trials.
  const auto other = score_candidates(setup, counts, candidates, 3, sim::Stream::trial, 3, 1);
  EXPECT_NE(point_json(candidates[0], one[0]).dump(), point_json(candidates[0], other[0]).dump());
}

TEST(CalibrationLoss, RhoConventions) {
  EXPECT_DOUBLE_EQ(rho_events_max(600.0, 22.4, 30.0), 600.0 * (30.0 / 22.4) * (30.0 / 22.4));
  // Per decision → per second → per decision gives ρ back; both leave alike at D = 1.
  const double per_second = rho_other_unit(600.0, sim::LeaveUnit::per_decision, 30.0);
  EXPECT_NEAR(rho_other_unit(per_second, sim::LeaveUnit::per_second, 30.0), 600.0, 1e-6);
  EXPECT_NEAR(-std::expm1(-30.0 / (1.0 + per_second)), 1.0 / 601.0, 1e-12);
}

TEST(CalibrationLoss, ItsProtocolRecordsEveryScenarioAndCount) {
  const CalibrationSetup setup = small_setup(600.0);
  const CalibrationCounts counts{.capacity_runs = 4, .fig4b_trials = 5, .inset_trials = 6, .fig5b_trials = 7};
  const fitness::Protocol p = calibration_protocol(setup, counts);
  std::vector<std::string> names;
  for (const fitness::Variant& v : p.variants) names.push_back(v.name);
  EXPECT_THAT(names, ::testing::ElementsAre("capacity_target", "capacity_small", "capacity_20", "fig4b", "inset_0.73",
                                            "inset_1.73", "inset_0.9", "inset_1.1", "inset_1.3", "fig5b"));
  EXPECT_EQ(p.variants[4].trials, 6);
  EXPECT_NEAR(p.variants[4].scenario.resources[1].radius, 0.25 * std::sqrt(0.73), 1e-12);
  EXPECT_EQ(p.variants[1].scenario.resources.size(), 1u);
  EXPECT_EQ(p.variants[1].scenario.resources[0].radius, 0.2);
  CalibrationCounts bad = counts;
  bad.inset_trials = 0;
  EXPECT_THROW(calibration_protocol(setup, bad), std::invalid_argument);
}

}  // namespace
}  // namespace swarmtune::paper
