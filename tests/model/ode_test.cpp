// The deterministic model: a closed-form steady state, the feasible set kept, error control that
// converges, appearance times, and bad options rejected.

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/model/model.h"
#include "sim/model/ode.h"
#include "tests/support/messages.h"

namespace swarmtune::sim::model {
namespace {

using swarmtune::test::message_of;

// ρ = 0, one resource: 0 = −θX + μ(1 − X/S)(N − X) is the quadratic aX² − bX + μN = 0 with
// a = μ/S, b = θ + μ + μN/S; the smaller root is the one in [0, min(S, N)].
double closed_form_rho0(double n, double s, double theta, double mu) {
  const double a = mu / s, b = theta + mu + mu * n / s;
  return (b - std::sqrt(b * b - 4 * a * mu * n)) / (2 * a);
}

Model one_resource(int n, double s, double theta, double rho, double mu) {
  Model m;
  m.robots = n;
  m.theta = theta;
  m.rho = rho;
  m.capacity = {s};
  m.entry = {mu};
  m.appears_at = {0.0};
  return m;
}

TEST(Ode, ReachesTheClosedFormSteadyStateWhenRhoIsZero) {
  for (const double s : {5.0, 10.0, 40.0}) {
    const Model m = one_resource(10, s, 0.01, 0.0, 0.002);
    const double expected = closed_form_rho0(10, s, 0.01, 0.002);
    // Slowest rate is |F'(X*)| = sqrt(b² − 4aμN) ≥ 0.01 s⁻¹, so 5000 s is > 50 time constants.
    const std::vector<double> x = integrate_to(m, {0.0}, 0.0, 5000.0);
    EXPECT_NEAR(x[0], expected, 1e-7) << "S = " << s;
  }
}

TEST(Ode, OneResourceTransientMatchesTheRiccatiSolution) {
  // ρ = 0: dX/dt = aX² − bX + μN is a Riccati equation with roots x₋ < x₊; from X(0) = 0,
  // X(t) = x₋ x₊ (1 − e^{−λt}) / (x₊ − x₋ e^{−λt}), λ = a(x₊ − x₋).
  const double n = 10, s = 10, theta = 0.01, mu = 0.002;
  const Model m = one_resource(10, s, theta, 0.0, mu);
  const double a = mu / s, b = theta + mu + mu * n / s, disc = std::sqrt(b * b - 4 * a * mu * n);
  const double xm = (b - disc) / (2 * a), xp = (b + disc) / (2 * a), lambda = a * (xp - xm);
  const OccupancyTrace trace = integrate_trace(m, 600.0, 10.0, 0);
  for (std::size_t row = 0; row < trace.samples(); ++row) {
    const double t = trace.times[row], e = std::exp(-lambda * t);
    EXPECT_NEAR(trace.on(row, 0), xm * xp * (1 - e) / (xp - xm * e), 1e-7) << "t = " << t;
  }
}

TEST(Ode, StaysInTheFeasibleSet) {
  for (const double ratio : {0.1, 0.5, 1.0, 3.0, 10.0}) {
    ModelConfig c;
    c.robots = 10;
    c.radii = {0.25, 0.25 * ratio, 0.1};
    const Model m = make_model(c);
    const OccupancyTrace trace = integrate_trace(m, 20000.0, 5.0, 0);
    for (std::size_t row = 0; row < trace.samples(); ++row) {
      double on = 0.0;
      for (int i = 0; i < 3; ++i) {
        EXPECT_GE(trace.on(row, i), 0.0);
        on += trace.on(row, i);
      }
      EXPECT_LE(on, 10.0 + 1e-9);
      EXPECT_GE(trace.outside(row), 0.0);
      EXPECT_NEAR(trace.outside(row) + on, 10.0, 1e-9);
    }
  }
}

TEST(Ode, TighterToleranceConvergesToTheSameSolution) {
  ModelConfig c;
  c.robots = 10;
  c.radii = {0.25, 0.4};
  const Model m = make_model(c);
  OdeOptions loose;
  loose.rtol = 1e-5;
  loose.atol = 1e-7;
  OdeOptions tight;
  tight.rtol = 1e-11;
  tight.atol = 1e-13;
  OdeStats loose_stats, tight_stats;
  const auto a = integrate_to(m, {0.5, 0.0}, 0.0, 20000.0, loose, &loose_stats);
  const auto b = integrate_to(m, {0.5, 0.0}, 0.0, 20000.0, tight, &tight_stats);
  EXPECT_NEAR(a[0], b[0], 1e-3);
  EXPECT_NEAR(a[1], b[1], 1e-3);
  EXPECT_GT(tight_stats.accepted, loose_stats.accepted);  // error control really adapts the step
}

TEST(Ode, DenseOutputSamplesAgreeWithSteppingOntoEachSampleTime) {
  ModelConfig c;
  c.robots = 10;
  c.radii = {0.25, 0.4};
  c.theta = 1.0 / 30.0;
  c.rho = 600.0;
  const Model m = make_model(c);
  const OccupancyTrace trace = integrate_trace(m, 3600.0, 7.0, 0);
  std::vector<double> x = {0.0, 0.0};
  double t = 0.0;
  for (std::size_t row = 0; row < trace.samples(); ++row) {
    x = integrate_to(m, x, t, trace.times[row]);
    t = trace.times[row];
    EXPECT_NEAR(trace.on(row, 0), x[0], 1e-6) << "t = " << t;
    EXPECT_NEAR(trace.on(row, 1), x[1], 1e-6) << "t = " << t;
  }
}

TEST(Ode, ResourceIsEmptyUntilItAppears) {
  ModelConfig c;
  c.robots = 10;
  c.radii = {0.25, 0.45};
  c.appears_at = {300.0, 0.0};  // the target appears at 300 s, as in Figure 5
  const OccupancyTrace trace = integrate_trace(make_model(c), 600.0, 1.0, 0);
  EXPECT_EQ(trace.on(300, 0), 0.0);  // t = 300 exactly: present but nobody there yet
  EXPECT_EQ(trace.on(299, 0), 0.0);
  EXPECT_GT(trace.on(301, 0), 0.0);
  EXPECT_GT(trace.on(299, 1), 0.0);
  EXPECT_EQ(trace.appears_at, (std::vector<double>{300.0, 0.0}));
}

TEST(Ode, TraceHasTheSampleGridAndHeader) {
  ModelConfig c;
  c.radii = {0.25, 0.3};
  const OccupancyTrace trace = integrate_trace(make_model(c), 10.0, 2.5, 0);
  EXPECT_EQ(trace.times, (std::vector<double>{0.0, 2.5, 5.0, 7.5, 10.0}));
  EXPECT_EQ(trace.columns(), 3u);
  EXPECT_EQ(trace.counts.size(), 15u);
  EXPECT_EQ(trace.target, 0);
  EXPECT_EQ(trace.outside(0), 10.0);
}

TEST(Ode, RejectsBadOptionsAndSamplingWithMessages) {
  const Model m = one_resource(10, 10, 0.01, 0.0, 0.001);
  OdeOptions o;
  o.rtol = 0.0;
  EXPECT_EQ(message_of([&] { integrate_to(m, {0.0}, 0, 1, o); }), "rtol = 0: must be in (0, 1)");
  o = {};
  o.atol = -1;
  EXPECT_EQ(message_of([&] { integrate_to(m, {0.0}, 0, 1, o); }), "atol = -1: must be a finite number > 0");
  EXPECT_EQ(message_of([&] { integrate_trace(m, 10.0, 0.0, 0); }),
            "sample_period = 0: must be a finite number > 0 (s)");
  EXPECT_EQ(message_of([&] { integrate_trace(m, -1.0, 1.0, 0); }), "duration = -1: must be a finite number >= 0 (s)");
  EXPECT_EQ(message_of([&] {
              integrate_to(m, {0.0, 1.0}, 0, 1);
            }),
            "x0: 2 values, must give one count per resource (1)");
}

}  // namespace
}  // namespace swarmtune::sim::model
