// fitness::find_target_size: the paper's "constantly preferred" procedure over pairs of radii.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fitness/target_size.h"
#include "sim/scenario.h"

namespace swarmtune::fitness {
namespace {

sim::Scenario short_group() {
  sim::Scenario sc = sim::figure4a_scenario();
  sc.duration = 600.0;
  return sc;
}

TEST(TargetSize, CountsEveryPairAndDoesNotDependOnTheThreadCount) {
  TargetSizeOptions o;
  o.radii = {0.45, 0.1, 0.25};  // sorted by the procedure
  o.trials = 3;
  o.seed = 9;
  o.threads = 1;
  const TargetSizeResult one = find_target_size(short_group(), o);
  o.threads = 2;
  const TargetSizeResult two = find_target_size(short_group(), o);
  EXPECT_EQ(one.radii, (std::vector<double>{0.1, 0.25, 0.45}));
  EXPECT_EQ(one.wins, two.wins);
  EXPECT_EQ(one.decided, two.decided);
  EXPECT_EQ(one.preferred, two.preferred);
  EXPECT_EQ(one.simulations, 3 * 3);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(one.wins[i][i], 0);
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(one.decided[i][j], one.decided[j][i]);
      if (i != j) {
        EXPECT_EQ(one.wins[i][j] + one.wins[j][i], one.decided[i][j]);
        EXPECT_LE(one.decided[i][j], 3);
      }
    }
    EXPECT_LE(one.worst_share[i], one.mean_share[i] + 1e-12);
  }
  const auto p = static_cast<std::size_t>(one.preferred);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_GE(one.worst_share[p], one.worst_share[i]);
}

TEST(TargetSize, ATinyResourceIsNeverPreferredOverOneThatHoldsTheGroup) {
  // A 0.06 m disc can hold at most one or two robots at once (its rim is within the 10 cm
  // avoidance range of its centre), so a quorum of 6 on it is impossible: every decided trial
  // goes to the 0.3 m resource.
  TargetSizeOptions o;
  o.radii = {0.06, 0.3};
  o.trials = 4;
  const TargetSizeResult r = find_target_size(short_group(), o);
  EXPECT_EQ(r.wins[0][1], 0);
  EXPECT_EQ(r.preferred, 1);
}

TEST(TargetSize, BadOptionsAreRejectedNamingTheField) {
  const sim::Scenario sc = short_group();
  TargetSizeOptions o;
  o.radii = {0.2};
  EXPECT_THROW(validate(o, sc), std::invalid_argument);
  o.radii = {0.2, 0.2};
  try {
    validate(o, sc);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0.2 m appears twice"), std::string::npos) << e.what();
  }
  o.radii = {0.2, 1.2};
  EXPECT_THROW(validate(o, sc), std::invalid_argument);
  o.radii = {0.2, 0.3};
  o.trials = 0;
  EXPECT_THROW(validate(o, sc), std::invalid_argument);
  o.trials = 1;
  o.radii = {0.6, 0.7};  // each fits, the two together do not
  EXPECT_THROW(validate(o, sc), std::invalid_argument);
}

}  // namespace
}  // namespace swarmtune::fitness
