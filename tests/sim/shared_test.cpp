// simulate_shared runs one seed for many leave rules by splitting one run where the rules'
// answers to a decision differ. It is only worth having if it is exact: every rule's trace must
// equal what simulate() returns for that rule alone, bit for bit, whatever the scenario.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/scenario.h"
#include "sim/world.h"

namespace swarmtune::sim {
namespace {

Scenario shipped(const std::string& name) {
  return load_scenario(std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/scenarios/" + name + ".toml");
}

// Rules that answer alike, nearly alike and very differently: duplicates, the paper's answer, the
// GA's plateau, never leaving (θ = 0), ignoring density (ρ = 0), two rules 0.01 apart in θ.
const std::vector<LeaveRule> kRules = {
    {1.0, 600.0}, {1.0, 600.0}, {0.05, 1e6}, {0.0, 0.0}, {1.0, 0.0},  {0.5, 1e3},  {0.51, 1e3},
    {0.9, 10.0},  {0.2, 1e9},   {0.3, 30.0}, {1.0, 1e4}, {0.02, 1e8}, {0.45, 5e6}, {0.7, 200.0},
};

Scenario with_rule(Scenario scenario, const LeaveRule& rule) {
  scenario.controller.theta = rule.theta;
  scenario.controller.rho = rule.rho;
  return scenario;
}

// Every rule's trace equals its own simulate(); returns how many distinct traces there were.
std::size_t expect_each_rule_exact(const Scenario& scenario, std::uint64_t seed, const std::string& name) {
  const std::vector<OccupancyTrace> shared = simulate_shared(scenario, seed, kRules);
  EXPECT_EQ(shared.size(), kRules.size());
  std::set<std::vector<double>> distinct;
  for (std::size_t k = 0; k < kRules.size() && k < shared.size(); ++k) {
    const OccupancyTrace alone = simulate(with_rule(scenario, kRules[k]), seed);
    const OccupancyTrace& s = shared[k];
    EXPECT_EQ(s.robots, alone.robots);
    EXPECT_EQ(s.resources, alone.resources);
    EXPECT_EQ(s.target, alone.target);
    EXPECT_EQ(s.duration, alone.duration);
    EXPECT_EQ(s.appears_at, alone.appears_at);
    EXPECT_EQ(s.times, alone.times) << name << " seed " << seed << " rule " << k;
    EXPECT_EQ(s.counts, alone.counts) << name << " seed " << seed << " rule " << k << " (theta " << kRules[k].theta
                                      << ", rho " << kRules[k].rho << ")";
    distinct.insert(alone.counts);
  }
  return distinct.size();
}

TEST(SimulateShared, EveryRuleGetsExactlyItsOwnRunOnFigure4A) {
  std::size_t distinct = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed)
    distinct += expect_each_rule_exact(figure4a_scenario(), seed, "fig4a");
  // The rules must really have parted ways, or the splitting was never exercised: at least half
  // of the 14 rules end with a trace of their own, on average over the seeds.
  EXPECT_GE(distinct, 6u * 7u);
}

TEST(SimulateShared, ExactWithTheEventsMaxDensityAndALateResource) {
  Scenario events_max = figure4a_scenario();
  events_max.controller.density = DensityMode::events_max;
  expect_each_rule_exact(events_max, 7, "fig4a_events_max");
  EXPECT_GE(expect_each_rule_exact(shipped("fig5"), 11, "fig5"), 4u);
}

TEST(SimulateShared, ExactWithCellListsAtOneHundredRobots) {
  Scenario table1 = shipped("table1_100");
  table1.duration = 600.0;
  EXPECT_GE(expect_each_rule_exact(table1, 12, "table1_100_600s"), 4u);
}

TEST(SimulateShared, ExactWithTheCalibrationsReadings) {
  // Q per second, collisions by proximity (the scan and the cell lists), walls counted, another
  // avoidance angle: θ and ρ still enter a run only at its decisions.
  Scenario readings = figure4a_scenario();
  readings.controller.leave_unit = LeaveUnit::per_second;
  readings.controller.count_range = 0.02;
  readings.controller.count_walls = true;
  readings.controller.avoid_angle_min_deg = 45.0;
  readings.controller.avoid_angle_max_deg = 135.0;
  EXPECT_GE(expect_each_rule_exact(readings, 13, "fig4a_readings"), 4u);
  Scenario table1 = shipped("table1_100");
  table1.duration = 300.0;
  table1.controller.count_range = 0.03;
  expect_each_rule_exact(table1, 14, "table1_100_proximity");
}

TEST(SimulateShared, IdenticalRulesShareOneRunAndNoRulesGiveNoRuns) {
  const Scenario scenario = figure4a_scenario();
  const std::vector<LeaveRule> same(5, LeaveRule{0.3, 100.0});
  const std::vector<OccupancyTrace> shared = simulate_shared(scenario, 3, same);
  const OccupancyTrace alone = simulate(with_rule(scenario, same.front()), 3);
  ASSERT_EQ(shared.size(), 5u);
  for (const OccupancyTrace& t : shared) EXPECT_EQ(t.counts, alone.counts);
  EXPECT_TRUE(simulate_shared(scenario, 3, {}).empty());
}

TEST(SimulateShared, RefusesARuleThatSimulateRefusesWithTheSameMessage) {
  const Scenario scenario = figure4a_scenario();
  const std::vector<LeaveRule> rules = {{0.5, 100.0}, {1.5, 100.0}};
  std::string alone, shared;
  try {
    simulate(with_rule(scenario, rules[1]), 1);
  } catch (const std::invalid_argument& e) {
    alone = e.what();
  }
  try {
    simulate_shared(scenario, 1, rules);
  } catch (const std::invalid_argument& e) {
    shared = e.what();
  }
  EXPECT_THAT(alone, ::testing::HasSubstr("theta"));
  EXPECT_EQ(shared, alone);
}

TEST(SimulateShared, TheRobotEngineOffersItAndAPlainCallableDoesNot) {
  const Engine robot = robot_engine();
  ASSERT_TRUE(robot.run_shared);
  const std::vector<LeaveRule> rules = {{1.0, 600.0}, {0.1, 1e6}};
  const std::vector<OccupancyTrace> shared = robot.run_shared(figure4a_scenario(), 9, rules);
  EXPECT_EQ(shared[1].counts, robot(with_rule(figure4a_scenario(), rules[1]), 9).counts);
  const Engine plain = [](const Scenario& s, std::uint64_t seed) { return simulate(s, seed); };
  EXPECT_TRUE(static_cast<bool>(plain));
  EXPECT_FALSE(plain.run_shared);
}

}  // namespace
}  // namespace swarmtune::sim
