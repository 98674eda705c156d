// The exact stochastic model: whole individuals in the feasible set, determinism by seed, and the
// mean of many runs converging on the ODE for a large group.

#include <gtest/gtest.h>

#include <cmath>

#include "sim/model/model.h"
#include "sim/model/ode.h"
#include "sim/model/ssa.h"
#include "sim/rng.h"

namespace swarmtune::sim::model {
namespace {

TEST(Ssa, CountsAreWholeNonNegativeAndSumToTheGroupForAnyParameters) {
  Rng params(42);
  for (int run = 0; run < 200; ++run) {
    ModelConfig c;
    c.robots = 1 + static_cast<int>(params.below(40));
    c.radii = {0.25, 0.25 * std::pow(10.0, params.uniform(-1.0, 1.0)),
               0.25 * std::pow(10.0, params.uniform(-1.0, 1.0))};
    c.theta = params.uniform(0.0, 0.05);
    c.rho = std::pow(10.0, params.uniform(0.0, 4.0));
    c.mu = params.uniform(1e-4, 1e-2);
    c.appears_at = {0.0, params.uniform(0.0, 500.0), 0.0};
    const Model m = make_model(c);
    Rng rng(derive_seed(7, {static_cast<std::uint64_t>(run)}));
    const OccupancyTrace trace = simulate_ssa(m, 3000.0, 10.0, 0, rng);
    for (std::size_t row = 0; row < trace.samples(); ++row) {
      double total = trace.outside(row);
      EXPECT_GE(trace.outside(row), 0.0);
      for (int i = 0; i < 3; ++i) {
        const double v = trace.on(row, i);
        EXPECT_GE(v, 0.0);
        EXPECT_EQ(v, std::floor(v));
        // Entry stops once X_i ≥ S_i, so X_i never passes ⌈S_i⌉.
        EXPECT_LE(v, std::ceil(m.capacity[static_cast<std::size_t>(i)]));
        if (trace.times[row] < m.appears_at[static_cast<std::size_t>(i)]) {
          EXPECT_EQ(v, 0.0);
        }
        total += v;
      }
      EXPECT_EQ(total, c.robots);
    }
  }
}

TEST(Ssa, SameSeedGivesTheSameTraceBytesAndAnotherSeedDoesNot) {
  ModelConfig c;
  c.robots = 10;
  c.radii = {0.25, 0.3};
  const Model m = make_model(c);
  Rng a(123), b(123), other(124);
  const std::string first = trace_to_csv(simulate_ssa(m, 36000.0, 1.0, 0, a));
  EXPECT_EQ(first, trace_to_csv(simulate_ssa(m, 36000.0, 1.0, 0, b)));
  EXPECT_NE(first, trace_to_csv(simulate_ssa(m, 36000.0, 1.0, 0, other)));
}

TEST(Ssa, FinalStateAgreesWithTheTracesLastRow) {
  ModelConfig c;
  c.robots = 10;
  c.radii = {0.25, 0.5};
  const Model m = make_model(c);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    Rng a(seed), b(seed);
    const OccupancyTrace trace = simulate_ssa(m, 5000.0, 1.0, 0, a);
    const std::vector<int> x = simulate_ssa_final(m, 5000.0, b);
    EXPECT_EQ(trace.on(trace.samples() - 1, 0), x[0]);
    EXPECT_EQ(trace.on(trace.samples() - 1, 1), x[1]);
  }
}

TEST(Ssa, MeanOfManyRunsMatchesTheOdeForALargeGroup) {
  // N = 1000, two resources of ratio 0.6 (one stable fixed point, so no bistability to average
  // over). By Kurtz's theorem the SSA's X/N follows the ODE up to O(1/√N) noise and O(1/N) bias.
  // 100 runs: the standard error of the mean is ≲ 0.5 individuals; tolerance 1% of N = 10.
  ModelConfig c;
  c.robots = 1000;
  c.radii = {0.25, 0.15};
  c.mu = 1e-4;  // μN = 0.1 s⁻¹ of entries, as for 100 individuals at Amé's μ
  const Model m = make_model(c);
  const OccupancyTrace ode = integrate_trace(m, 3000.0, 100.0, 0);
  const int runs = 100;
  std::vector<double> mean(ode.counts.size(), 0.0);
  for (int r = 0; r < runs; ++r) {
    Rng rng(derive_seed(99, {static_cast<std::uint64_t>(r)}));
    const OccupancyTrace s = simulate_ssa(m, 3000.0, 100.0, 0, rng);
    for (std::size_t j = 0; j < mean.size(); ++j) mean[j] += s.counts[j] / runs;
  }
  for (std::size_t j = 0; j < mean.size(); ++j) EXPECT_NEAR(mean[j], ode.counts[j], 10.0) << "entry " << j;
  // And the agreement is far better than the tolerance at the end (sanity on the statistic).
  const std::size_t last = mean.size() - 3;
  EXPECT_NEAR(mean[last + 1], ode.counts[last + 1], 3.0);
}

TEST(Ssa, OneResourceVisitsStatesWithTheExactStationaryDistribution) {
  // With one resource the SSA is a birth–death chain on X = 0..N: births λ_x = μ(1 − x/S)(N − x),
  // deaths δ_x = x θ/(1 + ρ(x/S)²). Detailed balance gives π_{x+1}/π_x = λ_x/δ_{x+1}. A long run's
  // time average must match π — a check of the propensities and of the waiting times, which the
  // mean-field comparison alone does not give. 2e6 s sampled every 10 s; the chain relaxes in
  // ~1/θ = 100 s, so ~2e4 independent samples: tolerance 0.015 per state, 0.05 on the mean.
  const int n = 10;
  const double s = 10.0, theta = 0.01, rho = 10.0, mu = 0.003;
  Model m;
  m.robots = n;
  m.theta = theta;
  m.rho = rho;
  m.capacity = {s};
  m.entry = {mu};
  m.appears_at = {0.0};
  std::vector<double> pi(n + 1, 1.0);
  for (int x = 0; x < n; ++x) {
    const double birth = mu * (1 - x / s) * (n - x);
    const double death = (x + 1) * theta / (1 + rho * ((x + 1) / s) * ((x + 1) / s));
    pi[static_cast<std::size_t>(x + 1)] = pi[static_cast<std::size_t>(x)] * birth / death;
  }
  double z = 0.0;
  for (double p : pi) z += p;
  for (double& p : pi) p /= z;
  Rng rng(2024);
  const OccupancyTrace trace = simulate_ssa(m, 2e6, 10.0, 0, rng);
  std::vector<double> seen(n + 1, 0.0);
  for (std::size_t row = 1000; row < trace.samples(); ++row)  // skip the first 1e4 s
    seen[static_cast<std::size_t>(trace.on(row, 0))] += 1.0 / static_cast<double>(trace.samples() - 1000);
  double mean_exact = 0.0, mean_seen = 0.0;
  for (int x = 0; x <= n; ++x) {
    EXPECT_NEAR(seen[static_cast<std::size_t>(x)], pi[static_cast<std::size_t>(x)], 0.015) << "x = " << x;
    mean_exact += x * pi[static_cast<std::size_t>(x)];
    mean_seen += x * seen[static_cast<std::size_t>(x)];
  }
  EXPECT_NEAR(mean_seen, mean_exact, 0.05);
}

TEST(Ssa, NobodyMovesWhenEveryRateIsZero) {
  Model m;
  m.robots = 5;
  m.theta = 0.0;
  m.rho = 0.0;
  m.capacity = {5.0};
  m.entry = {0.0};
  m.appears_at = {0.0};
  Rng rng(1);
  SsaStats stats;
  const OccupancyTrace trace = simulate_ssa(m, 100.0, 10.0, 0, rng, &stats);
  EXPECT_EQ(stats.events, 0);
  EXPECT_EQ(trace.samples(), 11u);
  EXPECT_EQ(trace.outside(10), 5.0);
}

}  // namespace
}  // namespace swarmtune::sim::model
