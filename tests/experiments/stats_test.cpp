// The statistics of `swarmtune experiment` against values computed by hand (scipy 1.10 for the
// binomial test and regression, the binomial sums for the order-statistic ranks).

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "experiments/analysis/stats.h"

namespace {

using namespace swarmtune::analysis;
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(BinomialTest, TwoSidedExactPValuesMatchHandValues) {
  EXPECT_NEAR(binomial_test(7, 10), 0.34375, 1e-12);  // 2 · 176/1024
  EXPECT_NEAR(binomial_test(61, 100), 0.0352002002177, 1e-10);
  EXPECT_NEAR(binomial_test(60, 100), 0.0568879336410, 1e-10);
  EXPECT_NEAR(binomial_test(21, 30), 0.0427739452571, 1e-10);      // the least k significant at 30
  EXPECT_NEAR(binomial_test(3, 20, 0.3), 0.2204182673807, 1e-10);  // asymmetric p0
}

TEST(BinomialTest, IsSymmetricAndOneAtTheCentre) {
  EXPECT_DOUBLE_EQ(binomial_test(5, 10), 1.0);
  EXPECT_NEAR(binomial_test(39, 100), binomial_test(61, 100), 1e-14);
  EXPECT_DOUBLE_EQ(binomial_test(0, 0), 1.0);
  EXPECT_NEAR(binomial_test(0, 6), 2.0 / 64.0, 1e-15);
}

TEST(BinomialCdf, SumsThePmf) {
  EXPECT_NEAR(binomial_cdf(11, 35, 0.5), 0.0204797957558, 1e-12);
  EXPECT_NEAR(binomial_cdf(12, 35, 0.5), 0.0447655394673, 1e-12);
  EXPECT_DOUBLE_EQ(binomial_cdf(35, 35, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(binomial_cdf(-1, 35, 0.5), 0.0);
}

TEST(MedianCi, ThirtyFiveTrialsUseRanksTwelveAndTwentyFour) {
  std::vector<double> values;
  for (int i = 35; i >= 1; --i) values.push_back(i);  // unsorted on purpose
  const MedianCi ci = median_ci(values, 0.95);
  EXPECT_EQ(ci.n, 35);
  EXPECT_DOUBLE_EQ(ci.median, 18.0);
  EXPECT_EQ(ci.low_rank, 12);
  EXPECT_EQ(ci.high_rank, 24);
  EXPECT_DOUBLE_EQ(ci.low, 12.0);
  EXPECT_DOUBLE_EQ(ci.high, 24.0);
  EXPECT_NEAR(ci.coverage, 1.0 - 2.0 * 0.0204797957558, 1e-12);
}

TEST(MedianCi, TooFewValuesFallBackToMinAndMaxWithTheirCoverage) {
  const MedianCi ci = median_ci({3.0, 1.0, 2.0, 4.0}, 0.95);
  EXPECT_DOUBLE_EQ(ci.median, 2.5);
  EXPECT_DOUBLE_EQ(ci.low, 1.0);
  EXPECT_DOUBLE_EQ(ci.high, 4.0);
  EXPECT_NEAR(ci.coverage, 1.0 - 2.0 / 16.0, 1e-15);
  // Six values are the fewest that reach 95 %: 1 − 2/64 = 0.969.
  EXPECT_NEAR(median_ci({1, 2, 3, 4, 5, 6}, 0.95).coverage, 1.0 - 2.0 / 64.0, 1e-15);
}

TEST(MedianCi, CensoredValuesSortAboveAndCensorTheMedianOnlyFromHalfOn) {
  // 5 of 11 censored: the median (rank 6) is still observed.
  std::vector<double> v = {1, 2, 3, 4, 5, 6, kInf, kInf, kInf, kInf, kInf};
  EXPECT_DOUBLE_EQ(median(v), 6.0);
  v[5] = kInf;  // 6 of 11
  EXPECT_TRUE(std::isinf(median(v)));
  EXPECT_TRUE(std::isinf(median({1.0, kInf})));
  EXPECT_TRUE(std::isnan(median({})));
}

TEST(LinearFit, MatchesHandValues) {
  const std::vector<double> x = {1, 2, 3, 4, 5}, y = {2.1, 3.9, 6.2, 7.8, 10.1};
  const LinearFit fit = linear_fit(x, y);
  EXPECT_NEAR(fit.slope, 1.99, 1e-12);
  EXPECT_NEAR(fit.intercept, 0.05, 1e-12);
  EXPECT_NEAR(fit.r2, 0.997305328900977, 1e-12);
  EXPECT_NEAR(fit.slope_se, 0.0597215762238978, 1e-12);
  EXPECT_NEAR(fit.p, 5.9415391117559e-05, 1e-12);
  EXPECT_EQ(fit.n, 5);
}

TEST(LinearFit, ExactLineHasRSquaredOneAndDegenerateInputIsNaN) {
  const LinearFit exact = linear_fit(std::vector<double>{0, 1, 2}, std::vector<double>{1, 3, 5});
  EXPECT_DOUBLE_EQ(exact.r2, 1.0);
  EXPECT_DOUBLE_EQ(exact.p, 0.0);
  EXPECT_TRUE(std::isnan(linear_fit(std::vector<double>{1, 1}, std::vector<double>{1, 2}).slope));
  EXPECT_TRUE(std::isnan(linear_fit(std::vector<double>{1, 2}, std::vector<double>{1, 2}).p));
}

TEST(StudentT, TwoSidedPValueAndIncompleteBeta) {
  EXPECT_NEAR(student_t_two_sided_p(2.0, 10), 0.0733880347707, 1e-11);
  EXPECT_NEAR(student_t_two_sided_p(-2.0, 10), 0.0733880347707, 1e-11);
  EXPECT_NEAR(incomplete_beta(2.5, 1.5, 0.3), 0.0889437231707, 1e-11);
  EXPECT_DOUBLE_EQ(student_t_two_sided_p(0.0, 5), 1.0);
}

TEST(LogSpaced, IncludesBothEnds) {
  const std::vector<double> r = log_spaced(0.04, 4.0, 3);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0], 0.04);
  EXPECT_NEAR(r[1], 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(r[2], 4.0);
}

}  // namespace
