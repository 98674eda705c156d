// Differential-drive kinematics (sim/kinematics.h) against the closed form of constant-twist
// motion: a circle of radius v/ω about a fixed centre, a straight line for ω = 0, a rotation on
// the spot for v = 0.

#include "sim/kinematics.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "sim/scenario.h"
#include "sim/world.h"

namespace swarmtune::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-9;  // m and rad: integration is exact per step, only rounding accumulates

// Signed difference a − b of two angles, wrapped into (−π, π].
double angle_diff(double a, double b) {
  double d = std::remainder(a - b, 2.0 * kPi);
  if (d <= -kPi) d += 2.0 * kPi;
  return d;
}

Pose pose_at(double x, double y, double heading) { return {x, y, std::cos(heading), std::sin(heading)}; }

TEST(Kinematics, ConstantTwistFollowsTheExactCircle) {
  // e-puck-like twist: v = 0.08 m/s, ω = 1.3 rad/s (radius ≈ 6.2 cm), 10 000 steps of 0.1 s
  // (≈ 207 turns). After every step the pose must be the closed-form one:
  //   centre = p0 + (v/ω)(−sin h0, cos h0),  h(t) = h0 + ω t,
  //   p(t)   = centre + (v/ω)(sin h(t), −cos h(t)).
  for (const double omega : {1.3, -0.7}) {
    const double v = 0.08, dt = 0.1, h0 = 0.4;
    const double k = v / omega;
    const Pose start = pose_at(0.2, -0.1, h0);
    const double cx = start.x - k * std::sin(h0), cy = start.y + k * std::cos(h0);
    const double rc = std::cos(omega * dt), rs = std::sin(omega * dt);
    Pose p = start;
    for (int n = 1; n <= 10000; ++n) {
      p = advance(p, v, omega, dt, rc, rs);
      const double h = h0 + omega * dt * n;
      ASSERT_NEAR(p.x, cx + k * std::sin(h), kTol) << "omega " << omega << " step " << n;
      ASSERT_NEAR(p.y, cy - k * std::cos(h), kTol) << "omega " << omega << " step " << n;
      ASSERT_NEAR(std::hypot(p.x - cx, p.y - cy), std::fabs(k), kTol) << "radius v/ω, step " << n;
      ASSERT_NEAR(angle_diff(std::atan2(p.s, p.c), h), 0.0, kTol) << "heading ω·t, step " << n;
    }
  }
}

TEST(Kinematics, TwistOverloadEqualsPrecomputedRotation) {
  const Pose start = pose_at(-0.3, 0.5, 2.0);
  const Twist t{0.1, 2.5};
  const Pose a = advance(start, t, 0.1);
  const Pose b = advance(start, 0.1, 2.5, 0.1, std::cos(0.25), std::sin(0.25));
  EXPECT_DOUBLE_EQ(a.x, b.x);
  EXPECT_DOUBLE_EQ(a.y, b.y);
  EXPECT_DOUBLE_EQ(a.c, b.c);
  EXPECT_DOUBLE_EQ(a.s, b.s);
}

TEST(Kinematics, ZeroOmegaIsAStraightLine) {
  const double v = 0.1, dt = 0.1, h0 = -2.2;
  const Pose start = pose_at(0.1, 0.3, h0);
  Pose p = start;
  for (int n = 1; n <= 5000; ++n) {
    p = advance(p, v, 0.0, dt, 1.0, 0.0);
    ASSERT_NEAR(p.x, start.x + v * dt * n * std::cos(h0), kTol) << "step " << n;
    ASSERT_NEAR(p.y, start.y + v * dt * n * std::sin(h0), kTol) << "step " << n;
    ASSERT_EQ(p.c, start.c) << "heading must not change on a straight run";
    ASSERT_EQ(p.s, start.s);
  }
}

TEST(Kinematics, ZeroSpeedRotatesOnTheSpot) {
  const double omega = 3.77, dt = 0.1, h0 = 1.0;
  const Pose start = pose_at(-0.4, 0.25, h0);
  const double rc = std::cos(omega * dt), rs = std::sin(omega * dt);
  Pose p = start;
  for (int n = 1; n <= 5000; ++n) {
    p = advance(p, 0.0, omega, dt, rc, rs);
    ASSERT_EQ(p.x, start.x) << "the centre must not move, step " << n;
    ASSERT_EQ(p.y, start.y) << "the centre must not move, step " << n;
    ASSERT_NEAR(angle_diff(std::atan2(p.s, p.c), h0 + omega * dt * n), 0.0, kTol) << "step " << n;
  }
}

TEST(Kinematics, WheelTwistFromWheelSpeeds) {
  const double b = 0.053;
  const Twist equal = wheel_twist(0.1, 0.1, b);
  EXPECT_DOUBLE_EQ(equal.v, 0.1);
  EXPECT_DOUBLE_EQ(equal.omega, 0.0);

  const Twist spin = wheel_twist(-0.1, 0.1, b);  // on the spot, counter-clockwise
  EXPECT_DOUBLE_EQ(spin.v, 0.0);
  EXPECT_DOUBLE_EQ(spin.omega, 0.2 / b);

  const Twist right = wheel_twist(0.1, 0.05, b);  // right wheel slower: clockwise
  EXPECT_DOUBLE_EQ(right.v, 0.075);
  EXPECT_DOUBLE_EQ(right.omega, -0.05 / b);
  // Turning radius of a differential drive: (b/2)·(v_r + v_l)/(v_r − v_l).
  EXPECT_NEAR(right.v / right.omega, 0.5 * b * (0.05 + 0.1) / (0.05 - 0.1), 1e-15);
}

TEST(Kinematics, WheelsTraceConcentricCirclesOfTheirOwnSpeed) {
  // Each wheel sits b/2 to the side of the centre; integrated through advance(), the left wheel
  // must travel v_l·t and the right v_r·t along their circles (arc length = speed × time).
  const double b = 0.053, vl = 0.06, vr = 0.11, dt = 0.1;
  const Twist t = wheel_twist(vl, vr, b);
  const Pose start = pose_at(0.0, 0.0, 0.3);
  const double k = t.v / t.omega;
  const double cx = -k * std::sin(0.3), cy = k * std::cos(0.3);
  EXPECT_NEAR(k - 0.5 * b, vl / t.omega, 1e-12) << "left wheel radius";
  EXPECT_NEAR(k + 0.5 * b, vr / t.omega, 1e-12) << "right wheel radius";
  Pose p = start;
  for (int n = 0; n < 100; ++n) p = advance(p, t, dt);
  // Left wheel position: centre of the robot + (b/2)·(−sin h, cos h).
  const double lx = p.x - 0.5 * b * p.s, ly = p.y + 0.5 * b * p.c;
  EXPECT_NEAR(std::hypot(lx - cx, ly - cy), vl / t.omega, 1e-9);
  const double turned = t.omega * dt * 100;
  EXPECT_NEAR(angle_diff(std::atan2(p.s, p.c), 0.3 + turned), 0.0, 1e-9);
}

TEST(Kinematics, SimulatorSpinRateIsTheOnTheSpotWheelTwist) {
  // World::spin_rate is the ω of the wheels at ∓cruise speed (docs/simulator.md's on-the-spot turns).
  Scenario sc = figure4a_scenario();
  sc.resources.clear();
  const World world(sc, {});
  const Twist t = wheel_twist(-sc.robot.cruise_speed, sc.robot.cruise_speed, sc.robot.wheel_base);
  EXPECT_DOUBLE_EQ(world.spin_rate, t.omega);
  EXPECT_DOUBLE_EQ(world.speed, sc.robot.cruise_speed);
}

}  // namespace
}  // namespace swarmtune::sim
