#pragma once
// The statistics the paper's Results use: medians with a distribution-free confidence interval
// (binomial order statistics), the exact two-sided binomial test, and least-squares lines with r²
// and the t-test on the slope. Plain functions on plain vectors; +∞ stands for a censored value
// (a run that never reached the event before its cap) and sorts above every observation.

#include <span>
#include <vector>

namespace swarmtune::analysis {

// P(X = k) and P(X ≤ k) for X ~ Binomial(n, p), summed in log space (exact enough for n ≤ 10⁶).
double binomial_pmf(int k, int n, double p);
double binomial_cdf(int k, int n, double p);

// Exact two-sided binomial test of k successes in n trials against probability p0, as R's
// binom.test: the sum of P(X = i) over every i no more likely than k (relative tolerance 1e-7).
// n = 0 gives 1.
double binomial_test(int k, int n, double p0 = 0.5);

// Median of the values (mean of the two middle ones for even n); NaN when empty. A +∞ in the
// middle gives +∞ (the median is censored).
double median(std::vector<double> values);

struct MedianCi {
  double median = 0.0;
  double low = 0.0, high = 0.0;     // the order statistics x_(l) and x_(n+1−l)
  int low_rank = 0, high_rank = 0;  // l and n+1−l, 1-based
  double coverage = 0.0;            // 1 − 2 P(B ≤ l − 1), B ~ Bin(n, 1/2): the exact level, ≥ `level`
                                    // unless n is too small to reach it (then l = 1: min and max)
  int n = 0;
};

// Distribution-free CI of the median: l is the largest rank with P(B ≤ l − 1) ≤ (1 − level)/2.
// For n = 35 at 95 %: ranks 12 and 24 (coverage 0.9592). Empty input: all NaN, n = 0.
MedianCi median_ci(std::vector<double> values, double level = 0.95);

struct LinearFit {
  double slope = 0.0, intercept = 0.0;
  double r2 = 0.0;        // squared Pearson correlation
  double slope_se = 0.0;  // standard error of the slope
  double t = 0.0;         // slope / slope_se
  double p = 1.0;         // two-sided t-test of slope = 0, n − 2 degrees of freedom; NaN for n < 3
  int n = 0;
};

// Ordinary least squares y = intercept + slope·x. Needs n ≥ 2 and x not all equal (else NaNs).
LinearFit linear_fit(std::span<const double> x, std::span<const double> y);

// I_x(a, b), the regularised incomplete beta function (continued fraction, Lentz's method).
double incomplete_beta(double a, double b, double x);
// Two-sided p-value of Student's t with `df` degrees of freedom.
double student_t_two_sided_p(double t, double df);

// n values from lo to hi, equally spaced in log, ends included (n = 1: lo).
std::vector<double> log_spaced(double lo, double hi, int n);

}  // namespace swarmtune::analysis
