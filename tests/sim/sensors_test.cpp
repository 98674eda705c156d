// The e-puck's sensors (sim/sensors.h) and the ground sensor (sim::resource_at): the sampled
// IR response, the geometry of proximity readings, the bounded noise, resource edges.

#include "sim/sensors.h"

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "sim/rng.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace swarmtune::sim {
namespace {

constexpr double kPi = std::numbers::pi;
double deg(double d) { return d * kPi / 180.0; }

// ---- sampled response ----

// A fixed table for the interpolation mechanics, independent of the shipped defaults: 3700 at
// contact, 300 at 3 cm, 0 at 6 cm, threshold 300.
SensorParams plain_table() {
  SensorParams p;
  p.ir_distance = {0.0, 0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05, 0.06};
  p.ir_reading = {3700, 2600, 1700, 1100, 700, 300, 120, 40, 0};
  p.ir_threshold = 300.0;
  return p;
}

TEST(IrResponseTable, TheDefaultIsEnkisEPuckModelCutAtTheTenCentimetresOfThePaper) {
  // Enki's e-puck IR model: m(c − x0²)/((x − x0)² + c − x0²), x in cm, m = 3731, x0 = 0.3, c = 0.7;
  // m below x0. The table's samples round it to whole readings.
  const SensorParams p;
  const auto enki = [](double x_cm) {
    return x_cm < 0.3 ? 3731.0 : 3731.0 * (0.7 - 0.09) / (x_cm * x_cm - 0.6 * x_cm + 0.7);
  };
  ASSERT_EQ(p.ir_distance.size(), p.ir_reading.size());
  for (std::size_t i = 0; i + 1 < p.ir_distance.size(); ++i)
    EXPECT_NEAR(p.ir_reading[i], enki(100.0 * p.ir_distance[i]), 0.5) << "sample " << i << " at " << p.ir_distance[i];
  const IrResponse response(p);
  EXPECT_GT(response(0.0999), 0.0);
  EXPECT_EQ(response(0.101), 0.0) << "nothing is detected beyond 10 cm (the paper)";
  EXPECT_NEAR(p.ir_threshold, enki(10.0), 0.5) << "the threshold is the reading of an obstacle 10 cm away";
  SensorParams quiet = p;
  quiet.ir_noise = 0.0;
  EXPECT_NEAR(trigger_distance(quiet), 0.10, 0.0006) << "without noise an obstacle on the axis triggers from 10 cm";
}

TEST(IrResponseTable, InterpolationHitsEveryTablePoint) {
  const SensorParams p;
  for (std::size_t i = 0; i < p.ir_distance.size(); ++i)
    EXPECT_DOUBLE_EQ(interpolate_response(p, p.ir_distance[i]), p.ir_reading[i]) << "sample " << i;
}

TEST(IrResponseTable, InterpolationIsLinearBetweenPoints) {
  const SensorParams p = plain_table();  // 0 → 3700, 0.005 → 2600, 0.01 → 1700, ..., 0.03 → 300, 0.04 → 120
  EXPECT_NEAR(interpolate_response(p, 0.0025), 3150.0, 1e-9);
  EXPECT_NEAR(interpolate_response(p, 0.0075), 2150.0, 1e-9);
  EXPECT_NEAR(interpolate_response(p, 0.0325), 255.0, 1e-9);  // 300 − 0.25·180
  EXPECT_NEAR(interpolate_response(p, 0.059), 4.0, 1e-9);     // 40 − 0.9·40
  // Clamped outside the table: contact below 0, the last reading (0) beyond the range.
  EXPECT_EQ(interpolate_response(p, -0.01), 3700.0);
  EXPECT_EQ(interpolate_response(p, 0.06), 0.0);
  EXPECT_EQ(interpolate_response(p, 1.0), 0.0);
}

TEST(IrResponseTable, ResampledTableMatchesInterpolationAcrossTheRange) {
  const SensorParams p = plain_table();
  const IrResponse response(p);
  EXPECT_DOUBLE_EQ(response.range(), 0.06);
  constexpr int kPoints = 60001;  // every micrometre of [0, range]
  for (int k = 0; k < kPoints; ++k) {
    const double d = response.range() * k / (kPoints - 1);
    ASSERT_NEAR(response(d), interpolate_response(p, d), 1e-9) << "distance " << d;
  }
  EXPECT_EQ(response(response.range()), 0.0);
  EXPECT_EQ(response(0.5), 0.0);
  EXPECT_EQ(response(-0.001), 3700.0) << "a negative distance reads as contact";
}

TEST(IrResponseTable, ResampledTableFollowsAnIrregularTable) {
  // A table whose knots are not on the 0.5 mm grid: the resampling error is then bounded by the
  // curvature over one cell, here ≤ (slope change) × 0.25 mm.
  SensorParams p;
  p.ir_distance = {0.0, 0.0033, 0.0171, 0.0444};
  p.ir_reading = {4000, 2500, 600, 0};
  const IrResponse response(p);
  EXPECT_DOUBLE_EQ(response.range(), 0.0444);
  const double slope_change = 1500.0 / 0.0033 - 1900.0 / 0.0138;  // the largest kink, per m
  for (int k = 0; k <= 4440; ++k) {
    const double d = 1e-5 * k;
    ASSERT_NEAR(response(d), interpolate_response(p, d), slope_change * 0.00025 + 1e-9) << "distance " << d;
  }
}

// ---- angular factor ----

TEST(Aperture, FactorIsOneOnTheAxisAndZeroOutsideTheCone) {
  const double ca = std::cos(deg(60.0));
  EXPECT_DOUBLE_EQ(aperture_factor(1.0, ca), 1.0);
  EXPECT_DOUBLE_EQ(aperture_factor(ca, ca), 0.0) << "the cone's edge";
  EXPECT_DOUBLE_EQ(aperture_factor(std::cos(deg(61.0)), ca), 0.0);
  EXPECT_DOUBLE_EQ(aperture_factor(-1.0, ca), 0.0);
  EXPECT_NEAR(aperture_factor(0.75, ca), 0.5, 1e-12);  // (0.75 − 0.5)/(1 − 0.5)
  // Monotone in the angle inside the cone.
  double last = 2.0;
  for (int a = 0; a < 60; ++a) {
    const double f = aperture_factor(std::cos(deg(a)), ca);
    EXPECT_LT(f, last) << a << " degrees";
    EXPECT_GT(f, 0.0);
    last = f;
  }
}

// ---- proximity readings ----

struct Bench {
  Scenario scenario = figure4a_scenario();
  SensorGeometry geometry{scenario};
  IrResponse response{scenario.sensors};
};

// Reading of one sensor for one obstacle disc, from the documented model: the sensor sits on the
// body edge at its bearing; reading = response(distance to the obstacle's surface) × aperture.
double expected_robot_reading(const Bench& b, double x, double y, double h, int sensor, double ox, double oy) {
  const double r = b.scenario.robot.body_radius;
  const double bearing = h + deg(kSensorBearingDeg[static_cast<std::size_t>(sensor)]);
  const double px = x + r * std::cos(bearing), py = y + r * std::sin(bearing);
  const double dist = std::hypot(ox - px, oy - py);
  const double cos_alpha = ((ox - px) * std::cos(bearing) + (oy - py) * std::sin(bearing)) / dist;
  return interpolate_response(b.scenario.sensors, dist - r) *
         aperture_factor(cos_alpha, std::cos(deg(b.scenario.sensors.ir_aperture_deg)));
}

TEST(Proximity, RobotStraightAheadReadsEquallyOnBothFrontSensorsAndNotBehind) {
  const Bench b;
  const double r = b.scenario.robot.body_radius;
  double last_front = 1e9;
  for (const double d : {0.0, 0.002, 0.01, 0.02, 0.03, 0.04}) {  // surface gap between the bodies
    // Robot at the arena's centre facing +x, another robot straight ahead, surfaces d apart.
    const double ox = 2.0 * r + d, oy = 0.0;
    ProximityReadings out;
    read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, nullptr, out);
    EXPECT_GT(out.robots[0], 0.0) << "d = " << d;
    EXPECT_NEAR(out.robots[0], out.robots[7], 1e-9) << "17° and 343° see the same obstacle, d = " << d;
    EXPECT_NEAR(out.robots[1], out.robots[6], 1e-9) << "50° and 310°, d = " << d;
    EXPECT_NEAR(out.robots[0], expected_robot_reading(b, 0, 0, 0, 0, ox, oy), 1e-9) << "d = " << d;
    EXPECT_NEAR(out.robots[1], expected_robot_reading(b, 0, 0, 0, 1, ox, oy), 1e-9) << "d = " << d;
    for (int k : {2, 3, 4, 5})
      EXPECT_EQ(out.robots[static_cast<std::size_t>(k)], 0.0) << "sensor " << k << ", d = " << d;
    for (int k = 0; k < kProximitySensors; ++k)
      EXPECT_EQ(out.wall[static_cast<std::size_t>(k)], 0.0) << "the wall is 0.93 m away, sensor " << k;
    EXPECT_LT(out.robots[0], last_front) << "readings fall with distance";
    last_front = out.robots[0];
  }
}

TEST(Proximity, RobotBeyondTheRangeReadsNothing) {
  const Bench b;
  const double r = b.scenario.robot.body_radius;
  const double ox = 2.0 * r + b.response.range() + 1e-6, oy = 0.0;
  ProximityReadings out;
  read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, nullptr, out);
  for (int k = 0; k < kProximitySensors; ++k) EXPECT_EQ(out.total(k), 0.0) << "sensor " << k;
}

TEST(Proximity, ReadingsRotateWithTheRobot) {
  // The same relative configuration, robot and obstacle rotated by 2.1 rad about the origin.
  const Bench b;
  const double r = b.scenario.robot.body_radius;
  const double h = 2.1;
  const double rel_x = 2.0 * r + 0.012, rel_y = 0.02;
  const double ox0 = rel_x, oy0 = rel_y;
  const double ox1 = rel_x * std::cos(h) - rel_y * std::sin(h), oy1 = rel_x * std::sin(h) + rel_y * std::cos(h);
  ProximityReadings a, c;
  read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox0, &oy0, 1, nullptr, a);
  read_proximity(b.geometry, b.response, 0.0, 0.0, std::cos(h), std::sin(h), &ox1, &oy1, 1, nullptr, c);
  for (int k = 0; k < kProximitySensors; ++k) {
    EXPECT_NEAR(a.robots[static_cast<std::size_t>(k)], c.robots[static_cast<std::size_t>(k)], 1e-9) << "sensor " << k;
    EXPECT_NEAR(a.robots[static_cast<std::size_t>(k)], expected_robot_reading(b, 0, 0, 0, k, ox0, oy0), 1e-9);
  }
  EXPECT_GT(a.robots[0], a.robots[7]) << "an obstacle to the left reads more on the left sensor";
}

TEST(Proximity, FacingTheWallReadsOnTheFrontSensorsOnly) {
  const Bench b;
  const double r = b.scenario.robot.body_radius;
  const double R = b.scenario.arena_radius;
  for (const double gap : {0.0, 0.005, 0.02, 0.035}) {
    // Centre on the +x axis, facing the wall, body surface `gap` from it.
    const double x = R - r - gap;
    ProximityReadings out;
    read_proximity(b.geometry, b.response, x, 0.0, 1.0, 0.0, nullptr, nullptr, 0, nullptr, out);
    // Sensor at bearing β sits at p = (x + r cos β, r sin β) and looks along u = (cos β, sin β):
    // the wall is at the positive root t of |p + t·u| = R.
    const auto wall_distance = [&](double beta) {
      const double px = x + r * std::cos(beta), py = r * std::sin(beta);
      const double pu = px * std::cos(beta) + py * std::sin(beta);
      return -pu + std::sqrt(pu * pu - (px * px + py * py - R * R));
    };
    for (int k = 0; k < kProximitySensors; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      EXPECT_EQ(out.robots[kk], 0.0);
      EXPECT_NEAR(out.wall[kk], interpolate_response(b.scenario.sensors, wall_distance(deg(kSensorBearingDeg[kk]))),
                  1e-6)
          << "sensor " << k << ", gap " << gap;
    }
    EXPECT_GT(out.wall[0], 0.0) << "gap " << gap;
    EXPECT_NEAR(out.wall[0], out.wall[7], 1e-9) << "symmetric about the axis, gap " << gap;
    EXPECT_NEAR(out.wall[1], out.wall[6], 1e-9);
    EXPECT_EQ(out.wall[3], 0.0) << "rear sensors face the far wall";
    EXPECT_EQ(out.wall[4], 0.0);
    EXPECT_GT(out.wall[0], out.wall[1]) << "17° is closer to the wall along its axis than 50°";
  }
}

TEST(Proximity, SubsetOfSensorsLeavesTheOthersUntouched) {
  const Bench b;
  const double r = b.scenario.robot.body_radius;
  const double ox = 2.0 * r + 0.01, oy = 0.0;
  ProximityReadings all, some;
  read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, nullptr, all);
  some.robots.fill(-1.0);
  some.wall.fill(-1.0);
  const std::array<int, 2> front = {0, 7};
  read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, nullptr, some, front);
  EXPECT_EQ(some.robots[0], all.robots[0]);
  EXPECT_EQ(some.robots[7], all.robots[7]);
  for (int k = 1; k < 7; ++k) EXPECT_EQ(some.robots[static_cast<std::size_t>(k)], -1.0) << "sensor " << k;
}

TEST(Proximity, NoiseIsRelativeWithUnitMean) {
  const Bench b;  // ir_noise = 0.1
  const double r = b.scenario.robot.body_radius;
  const double ox = 2.0 * r + 0.01, oy = 0.0;
  ProximityReadings clean;
  read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, nullptr, clean);
  Rng rng(77);
  double sum = 0.0;
  constexpr int kDraws = 20000;
  for (int n = 0; n < kDraws; ++n) {
    ProximityReadings noisy;
    read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, &rng, noisy);
    const double ratio = noisy.robots[0] / clean.robots[0];
    ASSERT_GE(ratio, 0.0) << "draw " << n;
    ASSERT_LE(std::fabs(ratio - 1.0), 0.5) << "σ = 0.1 relative noise, draw " << n;
    ASSERT_EQ(noisy.robots[3], 0.0) << "a zero reading stays zero";
    sum += ratio;
  }
  // Mean of (1 + 0.1·z): 1 within 5σ = 5 · 0.1 / √20000.
  EXPECT_NEAR(sum / kDraws, 1.0, 5.0 * 0.1 / std::sqrt(double(kDraws)));
}

// ---- bounded normal deviates ----

TEST(BoundedNormal, HasUnitMoments) {
  Rng rng(2024);
  constexpr int kDraws = 1'000'000;
  double sum = 0.0, sum2 = 0.0;
  for (int n = 0; n < kDraws; ++n) {
    const double z = bounded_normal(rng);
    sum += z;
    sum2 += z * z;
  }
  const double mean = sum / kDraws;
  const double sd = std::sqrt(sum2 / kDraws - mean * mean);
  // Mean: 5σ of the sample mean = 5/√10⁶ = 0.005. SD: a normal truncated near ±3.5 has
  // sd ≈ 0.997; the sample sd's own spread is 1/√(2·10⁶) ≈ 0.0007, so ±0.01 is generous.
  EXPECT_NEAR(mean, 0.0, 0.005);
  EXPECT_NEAR(sd, 1.0, 0.01);
}

TEST(BoundedNormal, NeverExceedsTheBound) {
  // The controller skips sensing where even the largest noise, 1 + σ·kNoiseBound, could not lift
  // a reading over the threshold (trigger_distance), so |z| ≤ kNoiseBound must hold exactly.
  Rng rng(2024);
  constexpr int kDraws = 1'000'000;
  double largest = 0.0;
  long beyond = 0;
  for (int n = 0; n < kDraws; ++n) {
    const double z = std::fabs(bounded_normal(rng));
    largest = std::max(largest, z);
    beyond += z > kNoiseBound ? 1 : 0;
  }
  EXPECT_EQ(beyond, 0) << "largest |z| = " << largest << " > kNoiseBound = " << kNoiseBound;
  // Through the sensor: a noisy reading stays within (1 ± σ·kNoiseBound) of the clean one.
  const Bench b;
  const double ox = 2.0 * b.scenario.robot.body_radius + 0.01, oy = 0.0;
  ProximityReadings clean;
  read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, nullptr, clean);
  for (int n = 0; n < 20000; ++n) {
    ProximityReadings noisy;
    read_proximity(b.geometry, b.response, 0.0, 0.0, 1.0, 0.0, &ox, &oy, 1, &rng, noisy);
    ASSERT_LE(std::fabs(noisy.robots[0] / clean.robots[0] - 1.0), b.scenario.sensors.ir_noise * kNoiseBound + 1e-12)
        << "draw " << n;
  }
}

TEST(BoundedNormal, TailsAreThoseOfTheNormal) {
  // P(|z| > 1) = 0.3173, P(|z| > 2) = 0.0455; 10⁶ draws give σ ≤ 0.0005.
  Rng rng(5);
  constexpr int kDraws = 1'000'000;
  long over1 = 0, over2 = 0;
  for (int n = 0; n < kDraws; ++n) {
    const double z = std::fabs(bounded_normal(rng));
    over1 += z > 1.0 ? 1 : 0;
    over2 += z > 2.0 ? 1 : 0;
  }
  EXPECT_NEAR(static_cast<double>(over1) / kDraws, 0.3173, 0.003);
  EXPECT_NEAR(static_cast<double>(over2) / kDraws, 0.0455, 0.002);
}

TEST(TriggerDistance, IsWhereTheLargestNoiseReachesTheThreshold) {
  const SensorParams p = plain_table();  // threshold 300, noise 0.1
  const double d = trigger_distance(p);
  const double gain = 1.0 + kNoiseBound * p.ir_noise;
  EXPECT_GT(interpolate_response(p, d - 0.0002) * gain, p.ir_threshold);
  EXPECT_LE(interpolate_response(p, d) * gain, p.ir_threshold);
  SensorParams quiet = p;
  quiet.ir_noise = 0.0;
  EXPECT_NEAR(trigger_distance(quiet), 0.03, 0.00021) << "without noise, where the table reads 300";
}

// ---- ground sensor ----

World two_resource_world(double appears_at = 0.0) {
  Scenario sc = figure4a_scenario();
  sc.resources[0].x = 0.3;
  sc.resources[0].y = 0.1;
  sc.resources[0].appears_at = appears_at;
  sc.resources[1].x = -0.45;
  sc.resources[1].y = -0.1;
  Rng rng(1);
  return make_world(sc, rng);
}

TEST(GroundSensor, SeesAResourceJustInsideItsEdgeAndNotJustOutside) {
  const World world = two_resource_world();
  for (std::size_t k = 0; k < 2; ++k) {
    const PlacedResource& p = world.resources[k];
    for (int a = 0; a < 36; ++a) {
      const double c = std::cos(deg(10.0 * a)), s = std::sin(deg(10.0 * a));
      const double in = p.radius - 1e-9, out = p.radius + 1e-9;
      EXPECT_EQ(resource_at(world, p.x + in * c, p.y + in * s, 0), static_cast<int>(k))
          << "resource " << k << ", " << 10 * a << "°";
      EXPECT_EQ(resource_at(world, p.x + out * c, p.y + out * s, 0), -1) << "resource " << k << ", " << 10 * a << "°";
    }
    EXPECT_EQ(resource_at(world, p.x, p.y, 0), static_cast<int>(k)) << "centre";
  }
  EXPECT_EQ(resource_at(world, 0.0, 0.9, 0), -1);
}

TEST(GroundSensor, AResourceIsNotSeenBeforeItAppears) {
  const World world = two_resource_world(/*appears_at=*/30.0);  // step 300 at 0.1 s
  ASSERT_EQ(world.appear_step[0], 300);
  const PlacedResource& p = world.resources[0];
  EXPECT_EQ(resource_at(world, p.x, p.y, 0), -1);
  EXPECT_EQ(resource_at(world, p.x, p.y, 299), -1);
  EXPECT_EQ(resource_at(world, p.x, p.y, 300), 0);
  EXPECT_EQ(resource_at(world, p.x, p.y, 100000), 0);
  // The other resource exists from the start.
  EXPECT_EQ(resource_at(world, world.resources[1].x, world.resources[1].y, 0), 1);
}

}  // namespace
}  // namespace swarmtune::sim
