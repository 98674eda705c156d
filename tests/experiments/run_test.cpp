// simulate_until draws what sim::simulate draws: its trace is a prefix of simulate()'s, so a run
// stopped at an event reports exactly the time the full run would have.

#include <gtest/gtest.h>

#include "experiments/analysis/run.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace {

using swarmtune::analysis::simulate_until;

swarmtune::sim::Scenario short_fig4a() {
  swarmtune::sim::Scenario s = swarmtune::sim::figure4a_scenario();
  s.duration = 300.0;
  return s;
}

TEST(SimulateUntil, WithoutStopEqualsSimulate) {
  const auto scenario = short_fig4a();
  const auto full = swarmtune::sim::simulate(scenario, 7);
  const auto mine = simulate_until(scenario, 7, {});
  EXPECT_EQ(mine.times, full.times);
  EXPECT_EQ(mine.counts, full.counts);
  EXPECT_EQ(mine.duration, full.duration);
  EXPECT_EQ(mine.appears_at, full.appears_at);
  EXPECT_EQ(mine.target, full.target);
}

TEST(SimulateUntil, StopsAtTheFirstAcceptedSampleOnAPrefixOfTheFullRun) {
  const auto scenario = short_fig4a();
  const auto full = swarmtune::sim::simulate(scenario, 11);
  // Stop at the first sample with anyone on a resource.
  const auto stopped = simulate_until(scenario, 11, [](std::span<const double> row, double) { return row[0] < 10.0; });
  ASSERT_LT(stopped.samples(), full.samples()) << "someone reaches a resource within 300 s";
  for (std::size_t i = 0; i < stopped.counts.size(); ++i) EXPECT_EQ(stopped.counts[i], full.counts[i]);
  EXPECT_LT(stopped.counts[stopped.counts.size() - stopped.columns()], 10.0);
  for (std::size_t row = 0; row + 1 < stopped.samples(); ++row) EXPECT_EQ(stopped.outside(row), 10.0);
  EXPECT_EQ(stopped.duration, full.duration) << "the cap stays the scenario's";
}

}  // namespace
