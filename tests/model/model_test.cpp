// Parameters of equation 2: the laws that turn radii into S_i and μ_i, the right-hand side and
// its Jacobian, and every bad field rejected with a message naming it.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sim/model/model.h"
#include "tests/support/messages.h"

namespace swarmtune::sim::model {
namespace {

using swarmtune::test::message_of;

ModelConfig two_resources() {
  ModelConfig c;
  c.robots = 10;
  c.radii = {0.25, 0.5};
  return c;
}

TEST(ModelConfig, CapacityResourceHostsTheGroupAndOthersScaleWithArea) {
  const Model m = make_model(two_resources());
  EXPECT_DOUBLE_EQ(m.capacity[0], 10.0);
  EXPECT_DOUBLE_EQ(m.capacity[1], 40.0);  // twice the radius, four times the area
  EXPECT_DOUBLE_EQ(m.theta, 0.01);        // Amé et al. defaults
  EXPECT_DOUBLE_EQ(m.rho, 1667.0);
  EXPECT_EQ(m.appears_at, (std::vector<double>{0.0, 0.0}));
}

TEST(ModelConfig, EntryRateFollowsPerimeterAreaOrConstantLaw) {
  ModelConfig c = two_resources();
  c.mu = 0.002;
  EXPECT_DOUBLE_EQ(make_model(c).entry[1], 0.004);
  c.entry = EntryLaw::area;
  EXPECT_DOUBLE_EQ(make_model(c).entry[1], 0.008);
  c.entry = EntryLaw::constant;
  EXPECT_DOUBLE_EQ(make_model(c).entry[1], 0.002);
  EXPECT_DOUBLE_EQ(make_model(c).entry[0], 0.002);
}

TEST(ModelConfig, CapacityOfPicksTheReferenceResource) {
  ModelConfig c = two_resources();
  c.capacity_index = 1;
  const Model m = make_model(c);
  EXPECT_DOUBLE_EQ(m.capacity[1], 10.0);
  EXPECT_DOUBLE_EQ(m.capacity[0], 2.5);
  EXPECT_DOUBLE_EQ(m.entry[1], c.mu);
  EXPECT_DOUBLE_EQ(m.entry[0], c.mu / 2);
}

TEST(ModelConfig, PackingRuleCountsBodiesCoveringAShareOfTheDisc) {
  ModelConfig c = two_resources();
  c.capacity = CapacityRule::packing;
  c.packing_fraction = 0.5;
  c.body_radius = 0.05;
  const Model m = make_model(c);
  EXPECT_DOUBLE_EQ(m.capacity[0], 0.5 * 25.0);
  EXPECT_DOUBLE_EQ(m.capacity[1], 0.5 * 100.0);
}

TEST(ModelConfig, RejectsEveryBadFieldNamingFieldValueAndRange) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto msg = [](auto edit) {
    ModelConfig c = two_resources();
    edit(c);
    return message_of([&] { make_model(c); });
  };
  EXPECT_EQ(msg([](ModelConfig& c) { c.robots = 0; }), "robots = 0: must be an integer >= 1");
  EXPECT_EQ(msg([](ModelConfig& c) { c.radii.clear(); }), "radii = []: must list at least one resource radius (m)");
  EXPECT_EQ(msg([](ModelConfig& c) { c.radii[1] = -0.2; }), "radii[1] = -0.2: must be > 0");
  EXPECT_EQ(msg([&](ModelConfig& c) { c.radii[0] = nan; }), "radii[0] = nan: must be a finite number > 0");
  EXPECT_EQ(msg([](ModelConfig& c) { c.capacity_index = 2; }),
            "capacity_index = 2: must name a resource, 0..1 (0-based)");
  EXPECT_EQ(msg([](ModelConfig& c) { c.theta = -1.0; }), "theta = -1: must be >= 0");
  EXPECT_EQ(msg([&](ModelConfig& c) { c.rho = inf; }), "rho = inf: must be a finite number >= 0");
  EXPECT_EQ(msg([](ModelConfig& c) { c.mu = 0.0; }), "mu = 0: must be > 0");
  EXPECT_EQ(msg([](ModelConfig& c) { c.appears_at = {0.0}; }),
            "appears_at = 1 values: must be empty or give one time per resource (2)");
  EXPECT_EQ(msg([](ModelConfig& c) { c.appears_at = {0.0, -3.0}; }), "appears_at[1] = -3: must be >= 0");
  EXPECT_EQ(msg([](ModelConfig& c) {
              c.capacity = CapacityRule::packing;
              c.packing_fraction = 1.5;
            }),
            "packing_fraction = 1.5: must be in (0, 1]");
  EXPECT_EQ(message_of([] { parse_entry_law("volume", "--entry"); }),
            "--entry = \"volume\": must be one of perimeter, area, constant");
  EXPECT_EQ(message_of([] { parse_capacity_rule("big", "--capacity-rule"); }),
            "--capacity-rule = \"big\": must be one of relative, packing");
}

TEST(Model, DerivativeIsEquationTwo) {
  const Model m = make_model(two_resources());
  const double x[2] = {3.0, 4.0};
  double f[2];
  derivative(m, 0.0, x, f);
  const double outside = 3.0;
  EXPECT_DOUBLE_EQ(f[0], -3.0 * 0.01 / (1 + 1667 * 0.09) + 0.001 * (1 - 0.3) * outside);
  EXPECT_DOUBLE_EQ(f[1], -4.0 * 0.01 / (1 + 1667 * 0.01) + 0.002 * (1 - 0.1) * outside);
}

TEST(Model, AbsentResourceDoesNotMove) {
  ModelConfig c = two_resources();
  c.appears_at = {0.0, 300.0};
  const Model m = make_model(c);
  const double x[2] = {1.0, 0.0};
  double f[2];
  derivative(m, 299.0, x, f);
  EXPECT_EQ(f[1], 0.0);
  derivative(m, 300.0, x, f);
  EXPECT_GT(f[1], 0.0);
}

TEST(Model, JacobianMatchesCentralDifferences) {
  ModelConfig c;
  c.robots = 20;
  c.radii = {0.25, 0.4, 0.15};
  const Model m = make_model(c);
  const double x[3] = {6.0, 5.0, 2.0};
  double jac[9];
  jacobian(m, x, jac);
  for (int j = 0; j < 3; ++j) {
    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
    const double h = 1e-5;
    xp[j] += h;
    xm[j] -= h;
    double fp[3], fm[3];
    derivative(m, 0.0, xp, fp);
    derivative(m, 0.0, xm, fm);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(jac[i * 3 + j], (fp[i] - fm[i]) / (2 * h), 1e-9) << i << "," << j;
  }
}

}  // namespace
}  // namespace swarmtune::sim::model
