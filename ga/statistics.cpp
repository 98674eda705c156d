#include "ga/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>

namespace swarmtune::ga {

double quantile(std::span<const double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> x(values.begin(), values.end());
  std::sort(x.begin(), x.end());
  const double h = static_cast<double>(x.size() - 1) * std::clamp(q, 0.0, 1.0);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, x.size() - 1);
  const double fraction = h - static_cast<double>(lo);
  // Equal neighbours (infinities included, which stand for "never" in some tables) need no
  // interpolation, and ∞ − ∞ would be NaN.
  if (fraction == 0.0 || x[lo] == x[hi]) return x[lo];
  return x[lo] + fraction * (x[hi] - x[lo]);
}

Wilcoxon wilcoxon_signed_rank(std::span<const double> a, std::span<const double> b, int exact_limit) {
  if (a.size() != b.size())
    throw std::invalid_argument(
        fmt::format("wilcoxon: {} values against {}; the samples must be paired", a.size(), b.size()));
  Wilcoxon out;
  std::vector<double> d;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double diff = a[i] - b[i];
    if (diff == 0.0) ++out.zeros;
    else d.push_back(diff);
  }
  const std::size_t n = d.size();
  out.n = static_cast<int>(n);
  if (n == 0) {
    out.method = "no non-zero differences";
    return out;
  }
  // Midranks of |d|, doubled so they are integers: a tie group over ranks r+1 .. r+t gets
  // 2r + t + 1 each.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return std::abs(d[i]) < std::abs(d[j]); });
  std::vector<long> rank2(n);
  double tie_term = 0.0;  // Σ (t³ − t)
  for (std::size_t r = 0; r < n;) {
    std::size_t end = r + 1;
    while (end < n && std::abs(d[order[end]]) == std::abs(d[order[r]])) ++end;
    const auto t = static_cast<long>(end - r);
    for (std::size_t k = r; k < end; ++k) rank2[order[k]] = 2 * static_cast<long>(r) + t + 1;
    tie_term += static_cast<double>(t * t * t - t);
    r = end;
  }
  long w_plus2 = 0, total2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    total2 += rank2[i];
    if (d[i] > 0) w_plus2 += rank2[i];
  }
  out.w_plus = 0.5 * static_cast<double>(w_plus2);
  out.w_minus = 0.5 * static_cast<double>(total2 - w_plus2);
  out.w = std::min(out.w_plus, out.w_minus);

  const auto nn = static_cast<double>(n);
  if (static_cast<int>(n) <= exact_limit) {
    // count[s]: sign assignments whose doubled W+ is s. As probabilities (divided by 2 at each
    // step) so that large n cannot overflow.
    std::vector<double> prob(static_cast<std::size_t>(total2) + 1, 0.0);
    prob[0] = 1.0;
    long reach = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const long r = rank2[i];
      for (long s = reach; s >= 0; --s) {
        const double half = 0.5 * prob[static_cast<std::size_t>(s)];
        prob[static_cast<std::size_t>(s)] = half;
        prob[static_cast<std::size_t>(s + r)] += half;
      }
      reach += r;
    }
    double lower = 0.0, upper = 0.0;
    for (long s = 0; s <= total2; ++s) {
      if (s <= w_plus2) lower += prob[static_cast<std::size_t>(s)];
      if (s >= w_plus2) upper += prob[static_cast<std::size_t>(s)];
    }
    out.p = std::min(1.0, 2.0 * std::min(lower, upper));
    out.exact = true;
    out.method = "exact";
  } else {
    const double mean = nn * (nn + 1.0) / 4.0;
    const double variance = nn * (nn + 1.0) * (2.0 * nn + 1.0) / 24.0 - tie_term / 48.0;
    const double deviation = out.w_plus - mean;
    const double corrected = std::max(0.0, std::abs(deviation) - 0.5);
    const double z = variance > 0.0 ? corrected / std::sqrt(variance) : 0.0;
    out.z = deviation < 0 ? -z : z;
    out.p = std::min(1.0, std::erfc(z / std::sqrt(2.0)));
    out.method = "normal, continuity- and tie-corrected";
  }
  return out;
}

std::vector<double> holm(std::span<const double> p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return p[i] < p[j]; });
  std::vector<double> adjusted(m);
  double running = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const double value = std::min(1.0, static_cast<double>(m - k) * p[order[k]]);
    running = std::max(running, value);
    adjusted[order[k]] = running;
  }
  return adjusted;
}

}  // namespace swarmtune::ga
