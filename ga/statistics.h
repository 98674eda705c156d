#pragma once
// Small statistics for comparing optimisers: quantiles, the Wilcoxon signed-rank test on paired
// samples, and Holm's step-down correction for many tests.

#include <span>
#include <string>
#include <vector>

namespace swarmtune::ga {

// Quantile q ∈ [0, 1] of `values` by linear interpolation between order statistics (Hyndman &
// Fan type 7, R's default): h = (n − 1)q, x[⌊h⌋] + (h − ⌊h⌋)(x[⌊h⌋+1] − x[⌊h⌋]). NaN when empty.
double quantile(std::span<const double> values, double q);

struct Wilcoxon {
  int n = 0;            // pairs with a non-zero difference (zeros are dropped, Wilcoxon's way)
  int zeros = 0;        // pairs dropped
  double w_plus = 0.0;  // sum of the (mid)ranks of |d| over positive d = a − b
  double w_minus = 0.0;
  double w = 0.0;  // min(W+, W−)
  double z = 0.0;  // normal approximation's z (0 when exact), signed like W+ − mean
  double p = 1.0;  // two-sided
  bool exact = false;
  std::string method;  // "exact" or "normal, continuity- and tie-corrected"
};

// Two-sided Wilcoxon signed-rank test of a − b (paired, same length). Exact when n ≤
// `exact_limit`: the null distribution of W+ is enumerated over all 2^n sign assignments of
// the (mid)ranks by dynamic programming on doubled ranks (integers even with ties), and
// p = min(1, 2 · min(P(W+ ≤ w+), P(W+ ≥ w+))). Otherwise the normal approximation with
// mean n(n+1)/4, variance n(n+1)(2n+1)/24 − Σ(t³ − t)/48 over tie groups of size t, and a
// continuity correction of 0.5: z = (|W+ − mean| − 0.5) / sd, p = erfc(z / √2).
// With n = 0, p = 1. Throws std::invalid_argument if the lengths differ.
Wilcoxon wilcoxon_signed_rank(std::span<const double> a, std::span<const double> b, int exact_limit = 50);

// Holm's step-down adjustment: with p sorted ascending p(1) ≤ … ≤ p(m),
// adj(i) = max_{j ≤ i} min(1, (m − j + 1) p(j)); returned in the input's order.
std::vector<double> holm(std::span<const double> p);

}  // namespace swarmtune::ga
