#include "experiments/analysis/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace swarmtune::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double log_pmf(int k, int n, double p) {
  if (p <= 0.0) return k == 0 ? 0.0 : -std::numeric_limits<double>::infinity();
  if (p >= 1.0) return k == n ? 0.0 : -std::numeric_limits<double>::infinity();
  const double kk = k, nn = n;
  return std::lgamma(nn + 1.0) - std::lgamma(kk + 1.0) - std::lgamma(nn - kk + 1.0) + kk * std::log(p) +
         (nn - kk) * std::log1p(-p);
}
}  // namespace

double binomial_pmf(int k, int n, double p) {
  if (k < 0 || k > n) return 0.0;
  return std::exp(log_pmf(k, n, p));
}

double binomial_cdf(int k, int n, double p) {
  if (k < 0) return 0.0;
  if (k >= n) return 1.0;
  double sum = 0.0;
  for (int i = 0; i <= k; ++i) sum += binomial_pmf(i, n, p);
  return std::min(1.0, sum);
}

double binomial_test(int k, int n, double p0) {
  if (n <= 0) return 1.0;
  // R's rule: every outcome whose probability does not exceed that of the observed one, with a
  // relative tolerance so that the mirror image of k under p0 = 1/2 is never lost to rounding.
  const double observed = binomial_pmf(k, n, p0) * (1.0 + 1e-7);
  double p = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double d = binomial_pmf(i, n, p0);
    if (d <= observed) p += d;
  }
  return std::min(1.0, p);
}

double median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  if (n % 2 == 1) return values[n / 2];
  const double a = values[n / 2 - 1], b = values[n / 2];
  if (std::isinf(a) || std::isinf(b)) return std::isinf(b) ? b : a;
  return 0.5 * (a + b);
}

MedianCi median_ci(std::vector<double> values, double level) {
  MedianCi ci;
  ci.n = static_cast<int>(values.size());
  if (values.empty()) {
    ci.median = ci.low = ci.high = ci.coverage = kNaN;
    return ci;
  }
  std::sort(values.begin(), values.end());
  ci.median = median(values);
  const int n = ci.n;
  const double tail = 0.5 * (1.0 - level);
  int l = 1;
  // Largest l with P(B ≤ l − 1) ≤ tail; l ≤ (n + 1) / 2 keeps the ranks ordered.
  for (int candidate = 1; candidate <= (n + 1) / 2; ++candidate) {
    if (binomial_cdf(candidate - 1, n, 0.5) <= tail) l = candidate;
    else break;
  }
  ci.low_rank = l;
  ci.high_rank = n + 1 - l;
  ci.low = values[static_cast<std::size_t>(l - 1)];
  ci.high = values[static_cast<std::size_t>(n - l)];
  ci.coverage = 1.0 - 2.0 * binomial_cdf(l - 1, n, 0.5);
  return ci;
}

LinearFit linear_fit(std::span<const double> x, std::span<const double> y) {
  LinearFit fit;
  const std::size_t n = std::min(x.size(), y.size());
  fit.n = static_cast<int>(n);
  if (n < 2) {
    fit.slope = fit.intercept = fit.r2 = fit.slope_se = fit.t = fit.p = kNaN;
    return fit;
  }
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < n; ++i) mx += x[i], my += y[i];
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - mx, dy = y[i] - my;
    sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
  }
  if (sxx <= 0.0) {
    fit.slope = fit.intercept = fit.r2 = fit.slope_se = fit.t = fit.p = kNaN;
    return fit;
  }
  fit.slope = sxy / sxx;
  fit.intercept = my - fit.slope * mx;
  fit.r2 = syy > 0.0 ? sxy * sxy / (sxx * syy) : 1.0;
  if (n < 3) {
    fit.slope_se = fit.t = fit.p = kNaN;
    return fit;
  }
  const double df = static_cast<double>(n) - 2.0;
  const double residual = std::max(0.0, syy - fit.slope * sxy);  // Σ (y − ŷ)²
  fit.slope_se = std::sqrt(residual / df / sxx);
  if (fit.slope_se == 0.0) {
    fit.t = fit.slope == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), fit.slope);
    fit.p = fit.slope == 0.0 ? 1.0 : 0.0;
    return fit;
  }
  fit.t = fit.slope / fit.slope_se;
  fit.p = student_t_two_sided_p(fit.t, df);
  return fit;
}

namespace {
// Continued fraction for I_x(a, b) (modified Lentz), converging for x < (a + 1) / (a + b + 2).
double beta_fraction(double a, double b, double x) {
  constexpr double tiny = 1e-300, eps = 1e-15;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const double mm = m;
    double num = mm * (b - mm) * x / ((a + 2.0 * mm - 1.0) * (a + 2.0 * mm));
    d = 1.0 + num * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1.0 + num / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    h *= d * c;
    num = -(a + mm) * (a + b + mm) * x / ((a + 2.0 * mm) * (a + 2.0 * mm + 1.0));
    d = 1.0 + num * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1.0 + num / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < eps) break;
  }
  return h;
}
}  // namespace

double incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double front =
      std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_fraction(a, b, x) / a;
  return 1.0 - front * beta_fraction(b, a, 1.0 - x) / b;
}

double student_t_two_sided_p(double t, double df) {
  if (!std::isfinite(t)) return std::isnan(t) ? kNaN : 0.0;
  // P(|T| > |t|) = I_{df/(df+t²)}(df/2, 1/2).
  return incomplete_beta(0.5 * df, 0.5, df / (df + t * t));
}

std::vector<double> log_spaced(double lo, double hi, int n) {
  std::vector<double> out;
  if (n <= 0) return out;
  if (n == 1) return {lo};
  const double a = std::log(lo), b = std::log(hi);
  for (int i = 0; i < n; ++i) out.push_back(i == n - 1 ? hi : std::exp(a + (b - a) * static_cast<double>(i) / (n - 1)));
  return out;
}

}  // namespace swarmtune::analysis
