// Fixed points and their stability, checked against cases worked out by hand.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "sim/model/fixed_points.h"
#include "sim/model/model.h"
#include "sim/model/ode.h"

namespace swarmtune::sim::model {
namespace {

TEST(FixedPoints, RhoZeroOneResourceIsTheQuadraticRootWithEigenvalueMinusRootOfDiscriminant) {
  // F(X) = aX² − bX + μN, a = μ/S, b = θ + μ + μN/S. One root in [0, min(S, N)], and
  // F'(X*) = 2aX* − b = −sqrt(b² − 4aμN) < 0: stable, eigenvalue known in closed form.
  const double n = 10, s = 10, theta = 0.01, mu = 0.002;
  Model m;
  m.robots = 10;
  m.theta = theta;
  m.rho = 0.0;
  m.capacity = {s};
  m.entry = {mu};
  m.appears_at = {0.0};
  const double a = mu / s, b = theta + mu + mu * n / s, disc = std::sqrt(b * b - 4 * a * mu * n);
  const auto points = find_fixed_points(m);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_NEAR(points[0].x[0], (b - disc) / (2 * a), 1e-9);
  EXPECT_NEAR(points[0].outside, n - (b - disc) / (2 * a), 1e-9);
  ASSERT_EQ(points[0].eigenvalues.size(), 1u);
  EXPECT_NEAR(points[0].eigenvalues[0].real(), -disc, 1e-12);
  EXPECT_EQ(points[0].eigenvalues[0].imag(), 0.0);
  EXPECT_EQ(points[0].stability, Stability::stable);
  EXPECT_LT(points[0].residual, 1e-12);
}

TEST(FixedPoints, TwoEqualResourcesHaveASymmetricSaddleAndTwoStableAggregates) {
  // Amé et al.'s cockroach result. At the symmetric point x₁ = x₂ = x the Jacobian is
  // [[d, c], [c, d]] with c = −μ(1 − u), d = −θ(1 − ρu²)/(1 + ρu²)² − μE/S + c (u = x/S,
  // E = N − 2x), so its eigenvalues are d + c (moving together) and d − c (one grows as the other
  // shrinks); d − c = −θ(1 − ρu²)/(1 + ρu²)² − μE/S > 0 makes it a saddle.
  ModelConfig config;
  config.robots = 10;
  config.radii = {0.25, 0.25};
  const Model m = make_model(config);
  const auto points = find_fixed_points(m);
  ASSERT_EQ(points.size(), 3u);
  const FixedPoint& sym = points[1];
  EXPECT_NEAR(sym.x[0], sym.x[1], 1e-9);
  const double s = m.capacity[0], u = sym.x[0] / s, e = 10 - 2 * sym.x[0], mu = m.entry[0];
  const double g = 1 + m.rho * u * u;
  const double c = -mu * (1 - u);
  const double d = -m.theta * (1 - m.rho * u * u) / (g * g) - mu * e / s + c;
  ASSERT_GT(d - c, 0.0);
  EXPECT_EQ(sym.stability, Stability::unstable);
  EXPECT_NEAR(sym.eigenvalues[0].real(), d - c, 1e-12);
  EXPECT_NEAR(sym.eigenvalues[1].real(), d + c, 1e-12);
  // The two aggregates mirror each other and are stable.
  EXPECT_NEAR(points[0].x[0], points[2].x[1], 1e-8);
  EXPECT_NEAR(points[0].x[1], points[2].x[0], 1e-8);
  EXPECT_EQ(points[0].stability, Stability::stable);
  EXPECT_EQ(points[2].stability, Stability::stable);
  EXPECT_EQ(points[2].favoured(), 0);
  EXPECT_EQ(points[0].favoured(), 1);
}

TEST(FixedPoints, StableOnesAttractTheOdeAndUnstableOnesRepel) {
  // Resource 2 1.5 times the radius: bistable. Start the ODE next to each fixed point.
  ModelConfig config;
  config.robots = 10;
  config.radii = {0.25, 0.375};
  const Model m = make_model(config);
  const auto points = find_fixed_points(m);
  ASSERT_EQ(points.size(), 3u);
  for (const FixedPoint& p : points) {
    const std::vector<double> start = {p.x[0] + 0.01, p.x[1] - 0.01};
    const std::vector<double> end = integrate_to(m, start, 0.0, 2e5);
    const double dist = std::hypot(end[0] - p.x[0], end[1] - p.x[1]);
    if (p.stability == Stability::stable) EXPECT_LT(dist, 1e-4);
    else EXPECT_GT(dist, 0.5);
  }
}

TEST(FixedPoints, EigenvaluesMatchTraceAndDeterminantOfTheJacobian) {
  ModelConfig config;
  config.robots = 10;
  config.radii = {0.25, 0.6};
  const Model m = make_model(config);
  for (const FixedPoint& p : find_fixed_points(m)) {
    double j[4];
    jacobian(m, p.x.data(), j);
    const double tr = j[0] + j[3], det = j[0] * j[3] - j[1] * j[2];
    const std::complex<double> root = std::sqrt(std::complex<double>(tr * tr / 4 - det, 0.0));
    EXPECT_NEAR(p.eigenvalues[0].real(), (tr / 2 + root).real(), 1e-12);
    EXPECT_NEAR(p.eigenvalues[1].real(), (tr / 2 - root).real(), 1e-12);
    EXPECT_EQ(p.stability == Stability::stable, tr < 0 && det > 0);
  }
}

TEST(FixedPoints, ThreeResourcesAreSearchedToo) {
  ModelConfig config;
  config.robots = 10;
  config.radii = {0.25, 0.25, 0.25};
  const auto points = find_fixed_points(make_model(config));
  int stable = 0;
  for (const FixedPoint& p : points) stable += p.stability == Stability::stable;
  EXPECT_EQ(stable, 3);  // one aggregate per identical resource
}

}  // namespace
}  // namespace swarmtune::sim::model
