// Figure 1's sweep: thread-count independence, the interval, and the two ends of the curve.

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/model/figure1.h"

namespace swarmtune::sim::model {
namespace {

Figure1Config small() {
  Figure1Config c;
  c.points = 7;
  c.trials = 200;
  return c;
}

TEST(Figure1, SweepIsByteIdenticalOnOneAndTwoThreads) {
  Figure1Config c = small();
  c.threads = 1;
  const std::string one = figure1_csv(c, figure1_sweep(c));
  c.threads = 2;
  EXPECT_EQ(one, figure1_csv(c, figure1_sweep(c)));
  c.seed = 2;
  EXPECT_NE(one, figure1_csv(c, figure1_sweep(c)));
}

TEST(Figure1, RatiosAreLogSpacedWithOneInTheMiddle) {
  const auto r = figure1_ratios(Figure1Config{});
  ASSERT_EQ(r.size(), 41u);
  EXPECT_DOUBLE_EQ(r.front(), 0.1);
  EXPECT_NEAR(r[20], 1.0, 1e-12);
  EXPECT_NEAR(r.back(), 10.0, 1e-12);
}

TEST(Figure1, GroupPicksResourceOneWhenSizesDifferAndSplitsWhenEqual) {
  const auto points = figure1_sweep(small());  // ratios 0.1, 0.215, 0.464, 1, 2.15, 4.64, 10
  EXPECT_GT(points[0].share1, 0.99);
  EXPECT_GT(points[6].share1, 0.99);
  EXPECT_GT(points[3].chose2, 60);  // equal resources: each chosen often
  EXPECT_GT(points[3].chose1, 60);
  for (const auto& p : points) {
    EXPECT_EQ(p.chose1 + p.chose2 + p.ties, p.trials);
    EXPECT_LE(p.ci_low, p.share1);
    EXPECT_GE(p.ci_high, p.share1);
  }
}

TEST(Figure1, WilsonIntervalMatchesKnownValues) {
  // 50/100: 0.5 ± 1.96·sqrt(0.25/100 + 1.96²/40000)/(1 + 1.96²/100) = [0.4038, 0.5962].
  const auto [lo, hi] = wilson_interval(50, 100);
  EXPECT_NEAR(lo, 0.4038, 1e-4);
  EXPECT_NEAR(hi, 0.5962, 1e-4);
  // 1000/1000 keeps a non-zero width below 1: [0.99617, 1].
  const auto [lo1, hi1] = wilson_interval(1000, 1000);
  EXPECT_NEAR(lo1, 0.99617, 1e-5);
  EXPECT_DOUBLE_EQ(hi1, 1.0);
}

TEST(Figure1, BifurcationIsBistableAroundEqualSizesOnly) {
  Figure1Config c;
  const auto rows = figure1_bifurcation(c, 41);
  int stable_at_tenth = 0, stable_at_one = 0, stable_at_ten = 0;
  for (const auto& row : rows) {
    if (row.point.stability != Stability::stable) continue;
    if (std::abs(row.ratio - 0.1) < 1e-9) ++stable_at_tenth;
    if (std::abs(row.ratio - 1.0) < 1e-9) ++stable_at_one;
    if (std::abs(row.ratio - 10.0) < 1e-9) {
      ++stable_at_ten;
      EXPECT_EQ(row.point.favoured(), 0);
    }
  }
  EXPECT_EQ(stable_at_tenth, 1);
  EXPECT_EQ(stable_at_one, 2);
  EXPECT_EQ(stable_at_ten, 1);
}

TEST(Figure1, RejectsBadConfigWithMessages) {
  Figure1Config c;
  c.ratio_max = 0.05;
  try {
    figure1_sweep(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "ratio_max = 0.05: must be > ratio_min (0.1)");
  }
  c = {};
  c.trials = 0;
  try {
    figure1_sweep(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "trials = 0: must be in [1, 1e8]");
  }
}

}  // namespace
}  // namespace swarmtune::sim::model
