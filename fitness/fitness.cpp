#include "fitness/fitness.h"

#include <algorithm>
#include <cmath>

namespace swarmtune::fitness {

// fitness = n · (1 − s/T) · (d/T) · c, with n the fraction of trials that chose, s and d the mean
// start and duration over the trials that chose, c the fraction of those choices that are the
// target and T the mean run length over all trials (every trial of a protocol normally has the
// same T). 0 when no trial chose.
//
// Confidence interval, by the delta method. Over m trials let z_i = 1 if trial i chose, and
// a_i = z_i·s_i, b_i = z_i·d_i, g_i = z_i·[target]. With Z, A, B, G their means,
//   n = Z, s = A/Z, d = B/Z, c = G/Z, so F = (Z − A/T) · B · G / (T · Z²),
// a smooth function of four means (T held fixed). Its gradient at the sample means,
//   ∂F/∂Z = B·G·(Z − 2u) / (T·Z³),  ∂F/∂A = −B·G / (T²·Z²),
//   ∂F/∂B = u·G / (T·Z²),           ∂F/∂G = u·B / (T·Z²),        u = Z − A/T,
// turns each trial into an influence ψ_i = ∇F · (x_i − x̄), and Var(F) ≈ Σψ_i² / (m·(m − 1)).
// The interval is F ± 1.96·√Var, clipped to [0, 1] where F lives. It is exact in the limit of
// many trials, costs one pass (no resampling, so nothing random and nothing slow inside a GA
// generation), and pooled over variants it treats the trials as one sample, which slightly
// overstates the variance of a stratified 50/50 design. With no choice at all, or a single
// trial, the interval collapses onto F.
FitnessSummary paper_fitness(std::span<const TrialRecord> trials) {
  FitnessSummary out;
  out.trials = static_cast<int>(trials.size());
  if (trials.empty()) return out;

  double sum_T = 0.0, sum_s = 0.0, sum_d = 0.0;
  int targets = 0;
  for (const TrialRecord& t : trials) {
    sum_T += t.run_duration;
    if (t.chosen < 0) continue;
    ++out.choices;
    sum_s += t.start;
    sum_d += t.duration;
    if (t.target) ++targets;
  }
  const double m = static_cast<double>(trials.size());
  out.T = sum_T / m;
  if (out.choices == 0 || out.T <= 0.0) return out;

  const double k = static_cast<double>(out.choices);
  out.n = k / m;
  out.s = sum_s / k;
  out.d = sum_d / k;
  out.c = static_cast<double>(targets) / k;
  const double T = out.T;
  out.fitness = out.n * (1.0 - out.s / T) * (out.d / T) * out.c;

  // Delta-method interval (see above).
  const double Z = out.n, A = sum_s / m, B = sum_d / m, G = static_cast<double>(targets) / m;
  const double u = Z - A / T;
  const double dZ = B * G * (Z - 2.0 * u) / (T * Z * Z * Z);
  const double dA = -B * G / (T * T * Z * Z);
  const double dB = u * G / (T * Z * Z);
  const double dG = u * B / (T * Z * Z);
  double sum_sq = 0.0;
  for (const TrialRecord& t : trials) {
    const bool chose = t.chosen >= 0;
    const double z = chose ? 1.0 : 0.0;
    const double a = chose ? t.start : 0.0;
    const double b = chose ? t.duration : 0.0;
    const double g = chose && t.target ? 1.0 : 0.0;
    const double psi = dZ * (z - Z) + dA * (a - A) + dB * (b - B) + dG * (g - G);
    sum_sq += psi * psi;
  }
  const double half = trials.size() > 1 ? 1.96 * std::sqrt(sum_sq / (m * (m - 1.0))) : 0.0;
  out.ci_low = std::clamp(out.fitness - half, 0.0, 1.0);
  out.ci_high = std::clamp(out.fitness + half, 0.0, 1.0);
  return out;
}

}  // namespace swarmtune::fitness
