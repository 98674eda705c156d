// Statistics on fixed inputs against values computed by hand (derivations beside each test).

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "ga/statistics.h"

namespace swarmtune::ga {
namespace {

TEST(Statistics, QuantilesInterpolateLikeRType7) {
  const std::vector<double> x{4.0, 1.0, 3.0, 2.0};
  // h = 3q: q = .25 → h = .75 → 1 + .75 = 1.75; q = .5 → 2.5; q = .75 → h = 2.25 → 3.25.
  EXPECT_DOUBLE_EQ(quantile(x, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(quantile(x, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile(x, 0.75), 3.25);
  EXPECT_DOUBLE_EQ(quantile(x, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(x, 1.0), 4.0);
  EXPECT_TRUE(std::isnan(quantile(std::vector<double>{}, 0.5)));
  // Infinity stands for "never": the median of {1, ∞, ∞} is ∞, the lower quartile 1 + .5·∞ = ∞.
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(quantile(std::vector<double>{1.0, inf, inf}, 0.5), inf);
  EXPECT_DOUBLE_EQ(quantile(std::vector<double>{1.0, 3.0, inf}, 0.5), 3.0);
}

TEST(Statistics, WilcoxonExactWithoutTies) {
  // d = a − b = 1, −2, 3, 4, 5: ranks 1..5, W+ = 1+3+4+5 = 13, W− = 2. Of the 2^5 = 32 sign
  // assignments, W+ ≤ 2 for {}, {1}, {2}: P = 3/32, two-sided p = 6/32 = 0.1875.
  const std::vector<double> a{11, 8, 13, 14, 15};
  const std::vector<double> b{10, 10, 10, 10, 10};
  const Wilcoxon w = wilcoxon_signed_rank(a, b);
  EXPECT_TRUE(w.exact);
  EXPECT_EQ(w.n, 5);
  EXPECT_DOUBLE_EQ(w.w_plus, 13.0);
  EXPECT_DOUBLE_EQ(w.w_minus, 2.0);
  EXPECT_DOUBLE_EQ(w.w, 2.0);
  EXPECT_DOUBLE_EQ(w.p, 0.1875);
  // Swapping the samples mirrors W+ and W− and keeps p.
  const Wilcoxon m = wilcoxon_signed_rank(b, a);
  EXPECT_DOUBLE_EQ(m.w_plus, 2.0);
  EXPECT_DOUBLE_EQ(m.p, 0.1875);
}

TEST(Statistics, WilcoxonExactAllOneSignAndZerosDropped) {
  // d = 0, 1, 2, 3, 4, 5, 6 → the zero is dropped, n = 6, all positive: W+ = 21, W− = 0.
  // P(W+ ≥ 21) = 1/64, two-sided p = 2/64 = 0.03125.
  const std::vector<double> a{0, 1, 2, 3, 4, 5, 6};
  const std::vector<double> b(7, 0.0);
  const Wilcoxon w = wilcoxon_signed_rank(a, b);
  EXPECT_EQ(w.zeros, 1);
  EXPECT_EQ(w.n, 6);
  EXPECT_DOUBLE_EQ(w.w_plus, 21.0);
  EXPECT_DOUBLE_EQ(w.p, 0.03125);
}

TEST(Statistics, WilcoxonExactWithTiedRanks) {
  // d = 1, −1, 2, 2: |d| ranks 1.5, 1.5, 3.5, 3.5. W+ = 1.5 + 3.5 + 3.5 = 8.5, W− = 1.5.
  // The 16 assignments' W+ (sums of a subset of {1.5, 1.5, 3.5, 3.5}): values ≤ 1.5 are {} (0)
  // and the two single 1.5s → P(W+ ≤ 1.5) = 3/16; P(W+ ≥ 8.5) likewise 3/16 by symmetry.
  // Two-sided p = 6/16 = 0.375.
  const std::vector<double> a{1, -1, 2, 2};
  const std::vector<double> b{0, 0, 0, 0};
  const Wilcoxon w = wilcoxon_signed_rank(a, b);
  EXPECT_DOUBLE_EQ(w.w_plus, 8.5);
  EXPECT_DOUBLE_EQ(w.w_minus, 1.5);
  EXPECT_DOUBLE_EQ(w.p, 0.375);
}

TEST(Statistics, WilcoxonNormalApproximationWithContinuityAndTies) {
  // Same d as the tied case, forced onto the normal approximation (exact_limit 0):
  // n = 4, mean = 4·5/4 = 5, variance = 4·5·9/24 − [(2³−2) + (2³−2)]/48 = 7.5 − 0.25 = 7.25,
  // z = (|8.5 − 5| − 0.5)/√7.25 = 3/2.692582 = 1.114172, p = erfc(z/√2) = 0.265205.
  const std::vector<double> a{1, -1, 2, 2};
  const std::vector<double> b{0, 0, 0, 0};
  const Wilcoxon w = wilcoxon_signed_rank(a, b, 0);
  EXPECT_FALSE(w.exact);
  EXPECT_NEAR(w.z, 1.114172, 1e-6);
  EXPECT_NEAR(w.p, 0.265205, 1e-6);
}

TEST(Statistics, WilcoxonNoDifferencesGivesPOne) {
  const std::vector<double> a{1, 2, 3};
  const Wilcoxon w = wilcoxon_signed_rank(a, a);
  EXPECT_EQ(w.n, 0);
  EXPECT_DOUBLE_EQ(w.p, 1.0);
  EXPECT_THROW(wilcoxon_signed_rank(a, std::vector<double>{1.0}), std::invalid_argument);
}

TEST(Statistics, WilcoxonExactAgreesWithNormalForLargeN) {
  // n = 40 differences 1..40 with signs alternating in pairs: the two methods must agree to
  // a few hundredths (the normal approximation is good there).
  std::vector<double> a, b;
  for (int i = 1; i <= 40; ++i) {
    a.push_back((i % 4 < 3 ? 1.0 : -1.0) * i);
    b.push_back(0.0);
  }
  const Wilcoxon exact = wilcoxon_signed_rank(a, b, 50);
  const Wilcoxon normal = wilcoxon_signed_rank(a, b, 0);
  EXPECT_TRUE(exact.exact);
  // The exact p counted here independently: ranks are 1..40 (no ties), W− is the sum of the
  // negative ones, and under H0 each of the 2^40 sign patterns is equally likely; ways[s] counts
  // the subsets of 1..40 summing to s. Two-sided: 2 · P(W ≤ min(W+, W−)).
  double w_minus = 0.0;
  for (int i = 1; i <= 40; ++i)
    if (a[static_cast<std::size_t>(i - 1)] < 0.0) w_minus += i;
  const int w_min = static_cast<int>(std::min(w_minus, 820.0 - w_minus));
  std::vector<double> ways(821, 0.0);
  ways[0] = 1.0;
  for (int r = 1; r <= 40; ++r)
    for (int t = 820; t >= r; --t) ways[static_cast<std::size_t>(t)] += ways[static_cast<std::size_t>(t - r)];
  double tail = 0.0;
  for (int t = 0; t <= w_min; ++t) tail += ways[static_cast<std::size_t>(t)];
  const double p_counted = std::min(1.0, 2.0 * tail / std::ldexp(1.0, 40));
  ASSERT_GT(p_counted, 0.001);  // the case is one where the two methods are both informative
  EXPECT_NEAR(exact.p, p_counted, 1e-12 * p_counted);
  // And the normal approximation within 20 % of it (0.0073 against 0.0064 when written).
  EXPECT_NEAR(normal.p, p_counted, 0.2 * p_counted);
}

TEST(Statistics, HolmStepsDownAndStaysMonotone) {
  // Sorted 0.01, 0.03, 0.04 → 3·0.01 = 0.03, 2·0.03 = 0.06, max(0.06, 1·0.04) = 0.06.
  const std::vector<double> p{0.01, 0.04, 0.03};
  const std::vector<double> adj = holm(p);
  ASSERT_EQ(adj.size(), 3u);
  EXPECT_DOUBLE_EQ(adj[0], 0.03);
  EXPECT_DOUBLE_EQ(adj[1], 0.06);
  EXPECT_DOUBLE_EQ(adj[2], 0.06);
  // Capped at 1.
  const std::vector<double> big = holm(std::vector<double>{0.5, 0.6});
  EXPECT_DOUBLE_EQ(big[0], 1.0);
  EXPECT_DOUBLE_EQ(big[1], 1.0);
}

}  // namespace
}  // namespace swarmtune::ga
