// The controller's state machine (paper, Materials and Methods; docs/simulator.md): every transition of
// Explore / Stay / BackToResource, the leave decision and its probability Q = θ/(1 + ρD²), and
// the density estimate D. Robots are posed by writing Swarm's arrays directly.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/calibrate.h"
#include "sim/rng.h"
#include "sim/scenario.h"
#include "sim/sensors.h"
#include "sim/world.h"
#include "tests/sim/swarm_setup.h"

namespace swarmtune::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// One resource of radius 0.25 m at the arena's centre, a second one far off to the left.
World lone_world(double theta = 1.0, double rho = 600.0) {
  Scenario sc = figure4a_scenario();
  sc.robots = 1;
  sc.resources[0].x = 0.0;
  sc.resources[0].y = 0.0;
  sc.resources[1].radius = 0.2;
  sc.resources[1].x = -0.7;
  sc.resources[1].y = 0.0;
  sc.controller.theta = theta;
  sc.controller.rho = rho;
  Rng rng(1);
  return make_world(sc, rng);
}

// One robot in Stay on resource 0; the caller poses it.
Swarm lone_swarm(const World& world, std::uint64_t seed = 1) {
  Rng placement(seed), rng(seed + 1);
  return make_swarm_on_resource(world, 0, 1, placement, rng);
}

void pose(Swarm& w, double x, double y, double heading) {
  w.x[0] = x;
  w.y[0] = y;
  w.robot[0].c = std::cos(heading);
  w.robot[0].s = std::sin(heading);
}

// A straight run that will not end by itself during the test.
void long_run(Swarm& w) {
  w.robot[0].motion = Motion::forward;
  w.robot[0].motion_left = 100000;
  w.robot[0].rc = 1.0;
  w.robot[0].rs = 0.0;
}

int ground(const World& world, const Swarm& w) {
  const double g = world.scenario.sensors.ground_offset;
  return resource_at(world, w.x[0] + g * w.robot[0].c, w.y[0] + g * w.robot[0].s, w.step);
}

TEST(Controller, DerivedStepCountsFollowTheScenario) {
  const World world = lone_world();
  EXPECT_EQ(world.decision_steps, 300);  // 30 s at 0.1 s
  EXPECT_EQ(world.avoid_steps, 10);      // 1 s
  EXPECT_EQ(world.back_steps, 50);       // 5 s
  EXPECT_DOUBLE_EQ(world.e_max, 30.0);   // decision / avoid
}

TEST(Controller, ExploreEntersStayWhenTheGroundSensorReachesAResource) {
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  w.robot[0].state = State::explore;
  w.robot[0].home = -1;
  pose(w, -0.355, 0.0, 0.0);  // ground sensor at −0.325, heading for the resource's edge at −0.25
  long_run(w);
  Rng rng(10);
  bool was_on = false;
  for (int k = 0; k < 30 && w.robot[0].state == State::explore; ++k) {
    was_on = ground(world, w) == 0;
    step(world, w, rng);
    if (!was_on) {
      ASSERT_EQ(w.robot[0].state, State::explore) << "entered Stay before the sensor saw the resource, step " << k;
    }
  }
  ASSERT_EQ(w.robot[0].state, State::stay);
  EXPECT_TRUE(was_on) << "the step that entered Stay began with the ground sensor on the resource";
  EXPECT_EQ(w.robot[0].home, 0);
  EXPECT_EQ(w.robot[0].decision_left, world.decision_steps);
  EXPECT_EQ(w.robot[0].events, 0);
  // The ground sensor is 3 cm ahead: the centre is still off the resource when it enters.
  EXPECT_GT(std::hypot(w.x[0], w.y[0]), 0.25);
}

TEST(Controller, ExploreIgnoresAResourceUntilItAppears) {
  Scenario sc = lone_world().scenario;
  sc.resources[0].appears_at = 1.0;  // step 10
  Rng prng(1), rng(2);
  const World world = make_world(sc, prng);
  Swarm w = make_swarm_on_resource(world, 0, 1, prng, rng);
  w.robot[0].state = State::explore;
  w.robot[0].home = -1;
  pose(w, 0.0, 0.0, 0.0);
  w.robot[0].motion = Motion::spin;  // turn on the spot, so the ground sensor stays over the resource
  w.robot[0].motion_left = -1;
  w.robot[0].rc = std::cos(0.1);
  w.robot[0].rs = std::sin(0.1);
  for (int k = 0; k < 10; ++k) {
    step(world, w, rng);
    ASSERT_EQ(w.robot[0].state, State::explore) << "the resource does not exist yet at step " << k;
  }
  step(world, w, rng);  // w.step was 10 at the start of this one
  EXPECT_EQ(w.robot[0].state, State::stay);
  EXPECT_EQ(w.robot[0].home, 0);
}

TEST(Controller, StayTurnsBackWhenTheGroundSensorLeavesTheResource) {
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  // At the edge heading outward: centre 0.221 m, ground sensor at 0.251 m, just off.
  pose(w, 0.221, 0.0, 0.0);
  long_run(w);
  ASSERT_EQ(w.robot[0].state, State::stay);
  ASSERT_EQ(ground(world, w), -1);
  Rng rng(3);
  step(world, w, rng);
  EXPECT_EQ(w.robot[0].state, State::back_to_resource);
  EXPECT_EQ(w.robot[0].motion, Motion::u_turn);
  EXPECT_EQ(w.robot[0].home, 0) << "BackToResource remembers where it was";
  EXPECT_EQ(w.robot[0].back_left, world.back_steps);
  // A U-turn of π at the spin rate, of which this step already turned one part; the centre stays.
  const int u_steps = static_cast<int>(std::ceil(kPi / (world.spin_rate * world.dt)));
  EXPECT_EQ(w.robot[0].motion_left, u_steps - 1);
  EXPECT_EQ(w.x[0], 0.221);
  EXPECT_EQ(w.y[0], 0.0);
  EXPECT_NEAR(std::fabs(std::atan2(w.robot[0].s, w.robot[0].c)), kPi / u_steps, 1e-12);
}

TEST(Controller, BackToResourceCompletesTheUTurnBeforeItCanStayAgain) {
  // The paper: "The robot performs a U-turn then keeps turning on the spot until it detects the
  // resource again." One U-turn step (20°) already brings the ground sensor back over the
  // resource, yet the robot must finish turning by π before it is in Stay again.
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  pose(w, 0.221, 0.0, 0.0);
  long_run(w);
  w.robot[0].decision_left = 123;
  Rng rng(4);
  step(world, w, rng);
  ASSERT_EQ(w.robot[0].state, State::back_to_resource);
  double turned = std::fabs(std::atan2(w.robot[0].s, w.robot[0].c));
  int steps = 1;
  bool saw_resource_while_turning = false;
  while (w.robot[0].state == State::back_to_resource && steps < 100) {
    saw_resource_while_turning = saw_resource_while_turning || ground(world, w) == 0;
    const double before = std::atan2(w.robot[0].s, w.robot[0].c);
    step(world, w, rng);
    ++steps;
    double delta = std::atan2(w.robot[0].s, w.robot[0].c) - before;
    if (delta > kPi) delta -= 2.0 * kPi;
    if (delta < -kPi) delta += 2.0 * kPi;
    if (w.robot[0].state == State::back_to_resource) {
      turned += std::fabs(delta);
      ASSERT_EQ(w.x[0], 0.221) << "BackToResource turns on the spot";
    }
  }
  ASSERT_TRUE(saw_resource_while_turning) << "the test needs the ground sensor back on the resource mid-turn";
  ASSERT_EQ(w.robot[0].state, State::stay);
  EXPECT_GE(turned, kPi - 1e-9) << "it turned only " << turned << " rad before Stay";
  EXPECT_LE(turned, kPi + 1e-9) << "the resource was under the sensor when the U-turn ended";
  EXPECT_EQ(w.robot[0].home, 0);
  // Back on the resource it resumes its random walk (a straight run, or a turn if that run was
  // drawn one step long).
  EXPECT_TRUE(w.robot[0].motion == Motion::forward || w.robot[0].motion == Motion::turn) << int(w.robot[0].motion);
  // The window runs on the clock at the resource: every step of the excursion counted and the
  // excursion did not restart it.
  EXPECT_EQ(w.robot[0].decision_left, 123 - steps)
      << "a short excursion neither restarts nor pauses the decision window";
}

TEST(Controller, BackToResourceGivesUpAfterTheTimeout) {
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  pose(w, 0.221, 0.0, 0.0);
  long_run(w);
  Rng rng(5);
  step(world, w, rng);
  ASSERT_EQ(w.robot[0].state, State::back_to_resource);
  // Carried away from the resource (as if pushed): it turns on the spot and never sees it again.
  pose(w, 0.6, 0.5, 0.0);
  int steps = 0;
  while (w.robot[0].state == State::back_to_resource && steps < 1000) {
    ASSERT_NE(w.robot[0].motion, Motion::forward) << "BackToResource only turns, step " << steps;
    step(world, w, rng);
    ++steps;
  }
  // back_left = 50 is set on the transition step and counts down once per later step.
  EXPECT_EQ(steps, world.back_steps);
  EXPECT_EQ(w.robot[0].state, State::explore);
  EXPECT_EQ(w.robot[0].home, -1);
  EXPECT_TRUE(w.robot[0].motion == Motion::forward || w.robot[0].motion == Motion::turn)
      << "Explore starts a random walk";
}

TEST(Controller, UTurnBecomesASpinInTheSameDirection) {
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  pose(w, 0.221, 0.0, 0.0);
  long_run(w);
  Rng rng(6);
  step(world, w, rng);
  ASSERT_EQ(w.robot[0].motion, Motion::u_turn);
  const double turn = w.robot[0].rs;
  pose(w, 0.6, 0.5, 0.0);  // off the resource, so it keeps turning
  const int u_steps = static_cast<int>(std::ceil(kPi / (world.spin_rate * world.dt)));
  for (int k = 1; k < u_steps; ++k) step(world, w, rng);
  EXPECT_EQ(w.robot[0].motion, Motion::spin);
  EXPECT_EQ(w.robot[0].motion_left, -1);
  EXPECT_EQ(w.robot[0].rs, turn) << "same direction of rotation";
  step(world, w, rng);
  EXPECT_EQ(w.robot[0].motion, Motion::spin);
}

TEST(Controller, StayLeavesAtADecisionWhenAloneWithThetaOne) {
  const World world = lone_world(/*theta=*/1.0);
  Swarm w = lone_swarm(world);
  pose(w, 0.0, 0.0, 0.3);
  long_run(w);
  w.robot[0].decision_left = 1;
  w.robot[0].events = 0;
  Rng rng(7);
  step(world, w, rng);
  EXPECT_EQ(w.robot[0].state, State::explore);
  EXPECT_EQ(w.robot[0].home, -1);
  EXPECT_EQ(w.robot[0].leaving, 0) << "it ignores the resource it just left";
  EXPECT_EQ(w.decisions, 1);
  EXPECT_EQ(w.leaves, 1);
}

TEST(Controller, StayNeverLeavesWithThetaZero) {
  const World world = lone_world(/*theta=*/0.0);
  Swarm w = lone_swarm(world);
  pose(w, 0.0, 0.0, 0.3);
  long_run(w);
  w.robot[0].decision_left = 1;
  w.robot[0].events = 5;
  Rng rng(8);
  step(world, w, rng);
  EXPECT_EQ(w.robot[0].state, State::stay);
  EXPECT_EQ(w.decisions, 1);
  EXPECT_EQ(w.leaves, 0);
  EXPECT_EQ(w.robot[0].decision_left, world.decision_steps) << "a new window starts";
  EXPECT_EQ(w.robot[0].events, 0) << "and its collision count restarts";
  EXPECT_DOUBLE_EQ(w.sum_events, 5.0);
  EXPECT_DOUBLE_EQ(w.sum_density, density_estimate(world.scenario.controller, world.e_max, 5));
  EXPECT_DOUBLE_EQ(w.sum_density, 5.0 / ControllerParams{}.c_ref) << "the default convention: events / c_ref";
}

TEST(Controller, ALeavingRobotIgnoresItsResourceUntilItIsOffIt) {
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  w.robot[0].state = State::explore;
  w.robot[0].home = -1;
  w.robot[0].leaving = 0;
  pose(w, 0.005, 0.0, 0.0);  // near the centre, heading for the edge at +0.25 m
  long_run(w);
  Rng rng(9);
  int on_steps = 0;
  while (ground(world, w) == 0) {
    step(world, w, rng);
    ASSERT_EQ(w.robot[0].state, State::explore) << "re-entered Stay on the resource it left, step " << on_steps;
    ASSERT_LT(++on_steps, 100);
  }
  // Ground sensor at 0.035 + 0.01·k m before step k: on the resource for k = 0..21.
  EXPECT_EQ(on_steps, 22);
  step(world, w, rng);  // this step begins with the ground sensor off: the flag clears
  EXPECT_EQ(w.robot[0].leaving, -1);
  EXPECT_EQ(w.robot[0].state, State::explore);
  // Facing back, the same resource is an ordinary one again.
  pose(w, w.x[0], w.y[0], kPi);
  long_run(w);
  for (int k = 0; k < 5 && w.robot[0].state == State::explore; ++k) step(world, w, rng);
  EXPECT_EQ(w.robot[0].state, State::stay);
  EXPECT_EQ(w.robot[0].home, 0);
}

TEST(Controller, ALeavingRobotStopsAtAnotherResource) {
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  w.robot[0].state = State::explore;
  w.robot[0].home = -1;
  w.robot[0].leaving = 0;   // it left resource 0 ...
  pose(w, -0.7, 0.0, 0.0);  // ... but is on resource 1
  long_run(w);
  Rng rng(10);
  step(world, w, rng);
  EXPECT_EQ(w.robot[0].state, State::stay);
  EXPECT_EQ(w.robot[0].home, 1);
  EXPECT_EQ(w.robot[0].leaving, -1);
}

TEST(Controller, ARobotAloneLeavesAtItsFirstDecisionWithThetaOne) {
  // Random walk on the resource with θ = 1: D = 0 (nobody to meet), so Q = 1 and it leaves at
  // the first decision. decision_left starts at decision_steps = 300 and counts down once per
  // step the robot begins at its resource (Stay or BackToResource): the window runs on the
  // clock. The decision is taken on the 300th such step if the robot is then in Stay on the
  // resource, else on the first later step that is — a decision never falls during an
  // excursion. So the robot leaves on the first step n ≥ 300 that begins in Stay and does not
  // turn into BackToResource.
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Scenario sc = lone_world().scenario;
    sc.resources[0].radius = 0.45;
    Rng prng(seed), rng(seed + 100);
    const World world = make_world(sc, prng);
    Swarm w = make_swarm_on_resource(world, 0, 1, prng, rng);
    int at_resource = 0, expected = 0, excursions = 0;
    while (w.robot[0].state != State::explore && at_resource < 5000) {
      const bool in_stay = w.robot[0].state == State::stay;
      ++at_resource;
      step(world, w, rng);
      const bool turned_back = in_stay && w.robot[0].state == State::back_to_resource;
      excursions += turned_back ? 1 : 0;
      if (expected == 0 && at_resource >= world.decision_steps && in_stay && !turned_back) expected = at_resource;
    }
    ASSERT_EQ(w.robot[0].state, State::explore) << "seed " << seed;
    EXPECT_EQ(at_resource, expected) << "seed " << seed << ", " << excursions << " excursions";
    EXPECT_GE(at_resource, world.decision_steps);
    EXPECT_EQ(w.decisions, 1) << "seed " << seed;
    EXPECT_EQ(w.leaves, 1) << "seed " << seed;
    EXPECT_EQ(w.robot_events, 0) << "alone: no collisions with robots";
  }
}

TEST(Controller, ARobotSpinningOnItsResourceLeavesAfterExactlyDecisionSteps) {
  const World world = lone_world();
  Swarm w = lone_swarm(world);
  pose(w, 0.0, 0.0, 0.0);
  w.robot[0].motion = Motion::spin;
  w.robot[0].motion_left = -1;
  w.robot[0].rc = std::cos(0.2);
  w.robot[0].rs = std::sin(0.2);
  Rng rng(11);
  int steps = 0;
  while (w.robot[0].state == State::stay && steps < 1000) {
    step(world, w, rng);
    ++steps;
  }
  EXPECT_EQ(steps, world.decision_steps);
  EXPECT_EQ(w.step, 300);
}

TEST(Controller, StaysOnTheHighestResourceIndexAndRejectsMore) {
  // Swarm::home and Swarm::leaving are int8: validate() must refuse a 128th resource, and a robot
  // on resource 126 (the last one allowed) must stay. 127 fixed 2 cm patches, placement_gap 0.
  Scenario sc = figure4a_scenario();
  sc.resources.clear();
  sc.robots = 1;
  sc.placement_gap = 0.0;
  for (int iy = -9; iy <= 9 && sc.resources.size() < 128; ++iy)
    for (int ix = -9; ix <= 9 && sc.resources.size() < 128; ++ix) {
      const double x = 0.1 * ix, y = 0.1 * iy;
      if (std::hypot(x, y) > 0.85) continue;
      Resource r;
      r.radius = 0.02;
      r.x = x;
      r.y = y;
      sc.resources.push_back(r);
    }
  ASSERT_EQ(sc.resources.size(), 128u);
  try {
    validate(sc);
    ADD_FAILURE() << "128 resources accepted, but Swarm::home is an int8";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("resources"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("127"), std::string::npos) << e.what();
  }
  sc.resources.pop_back();
  ASSERT_NO_THROW(validate(sc));
  Rng prng(1), rng(2);
  const World world = make_world(sc, prng);
  Swarm w = make_swarm(world, prng, rng);
  const PlacedResource& last = world.resources[126];
  pose(w, last.x - 0.03, last.y, 0.0);  // ground sensor on the centre of resource 126
  w.robot[0].motion = Motion::spin;
  w.robot[0].motion_left = -1;
  w.robot[0].rc = std::cos(0.05);
  w.robot[0].rs = std::sin(0.05);
  ASSERT_EQ(ground(world, w), 126);
  step(world, w, rng);
  ASSERT_EQ(w.robot[0].state, State::stay);
  EXPECT_EQ(w.robot[0].home, 126);
  step(world, w, rng);
  EXPECT_EQ(w.robot[0].state, State::stay) << "it is still on its resource";
}

// ---- obstacle avoidance and collision events ----

// Robots 1.. are parked far apart; robot 0 is posed by the caller.
struct Crowd {
  World world;
  Swarm w;
  Rng rng{3};
};

Crowd crowd(int robots, double noise, const SensorParams* sensors = nullptr) {
  Scenario sc = figure4a_scenario();
  sc.resources.clear();
  sc.robots = robots;
  if (sensors) sc.sensors = *sensors;
  sc.sensors.ir_noise = noise;
  Rng prng(4), rng(5);
  World world(sc, {});
  Swarm w = make_swarm(world, prng, rng);
  return {std::move(world), std::move(w)};
}

// A robot parked on a long straight run (tests/sim/swarm_setup.h).
constexpr auto park = test::hold_straight;

TEST(Avoidance, ARobotAheadStartsAManoeuvreAndCountsAnEvent) {
  Crowd c = crowd(2, 0.0);
  park(c.w, 0, 0.0, 0.0, 0.0);
  park(c.w, 1, 0.09, 0.005, 0.0);  // 2 cm gap, slightly to the left, heading away
  step(c.world, c.w, c.rng);
  EXPECT_EQ(c.w.robot[0].motion, Motion::avoid);
  EXPECT_EQ(c.w.robot[0].events, 1);
  EXPECT_EQ(c.w.robot_events, 1);
  EXPECT_EQ(c.w.wall_events, 0);
  EXPECT_LT(c.w.robot[0].rs, 0.0) << "obstacle on the left: turn clockwise";
  EXPECT_EQ(c.w.robot[0].motion_left, c.world.avoid_steps - 1) << "one 1 s manoeuvre, one step already turned";
  // The manoeuvre runs its course, then a straight run; one event, not one per step.
  for (int k = 1; k < c.world.avoid_steps; ++k) {
    ASSERT_EQ(c.w.robot[0].motion, Motion::avoid) << k;
    step(c.world, c.w, c.rng);
  }
  EXPECT_NE(c.w.robot[0].motion, Motion::avoid);
  EXPECT_EQ(c.w.robot[0].events, 1);
}

TEST(Avoidance, TheWallStartsAManoeuvreButIsNoCollisionEvent) {
  Crowd c = crowd(1, 0.0);
  park(c.w, 0, 1.0 - 0.035 - 0.02, 0.0, 0.0);  // facing the wall, 2 cm from it
  step(c.world, c.w, c.rng);
  EXPECT_EQ(c.w.robot[0].motion, Motion::avoid);
  EXPECT_EQ(c.w.robot[0].events, 0) << "D counts encounters with robots only";
  EXPECT_EQ(c.w.wall_events, 1);
  EXPECT_EQ(c.w.robot_events, 0);
}

TEST(Avoidance, ARobotBehindIsIgnored) {
  Crowd c = crowd(2, 0.0);
  park(c.w, 0, 0.0, 0.0, 0.0);
  park(c.w, 1, -0.075, 0.0, kPi);  // touching distance, behind, heading away
  step(c.world, c.w, c.rng);
  EXPECT_EQ(c.w.robot[0].motion, Motion::forward);
  EXPECT_EQ(c.w.robot[0].events, 0);
}

TEST(Avoidance, SensingIsNeverSkippedWhenTheReadingsWouldTrigger) {
  // The step skips sensing when the nearest robot is farther than trigger_distance + 2r (centre
  // to centre) and the wall is far: the bound holds for ONE obstacle, but readings add up over
  // every robot in a sensor's cone. Two robots each 0.1005 m away (beyond the noise-free
  // trigger distance of 0.03 m + 2r) at bearings −37° and 3.77° give the 343° sensor a total
  // of ≈ 335 > 300 with no noise at all, yet the robot does not avoid. (A fixed table — 300 at
  // 3 cm, 0 at 6 cm — so the geometry does not move with the shipped defaults.)
  SensorParams plain;
  plain.ir_distance = {0.0, 0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05, 0.06};
  plain.ir_reading = {3700, 2600, 1700, 1100, 700, 300, 120, 40, 0};
  plain.ir_threshold = 300.0;
  Crowd c = crowd(3, 0.0, &plain);
  const double cc = 0.1005;
  const double b1 = -37.0 * kPi / 180.0, b2 = 3.7716935 * kPi / 180.0;
  park(c.w, 0, 0.0, 0.0, 0.0);
  park(c.w, 1, cc * std::cos(b1), cc * std::sin(b1), b1);  // both heading straight away
  park(c.w, 2, cc * std::cos(b2), cc * std::sin(b2), b2);
  ProximityReadings prox;
  read_proximity(c.world.geometry, c.world.ir, 0.0, 0.0, 1.0, 0.0, c.w.x.data() + 1, c.w.y.data() + 1, 2, nullptr,
                 prox);
  ASSERT_GT(prox.total(7), c.world.scenario.sensors.ir_threshold) << "the full sensor model says: avoid";
  const double single = 2.0 * c.world.scenario.robot.body_radius + trigger_distance(c.world.scenario.sensors);
  ASSERT_GT(cc, single) << "each robot alone is beyond the single-obstacle trigger distance";
  step(c.world, c.w, c.rng);
  EXPECT_EQ(c.w.robot[0].motion, Motion::avoid);
}

// ---- D and Q ----

TEST(DensityEstimate, EventsMaxIsEventsOverTheMostThatFit) {
  ControllerParams p;
  p.density = DensityMode::events_max;
  const double e_max = 30.0;
  for (int e = 0; e <= 45; ++e)
    EXPECT_DOUBLE_EQ(density_estimate(p, e_max, e), std::min(1.0, e / 30.0)) << e << " events";
  EXPECT_DOUBLE_EQ(density_estimate(p, e_max, 0), 0.0);
  EXPECT_DOUBLE_EQ(density_estimate(p, e_max, 15), 0.5);
  EXPECT_DOUBLE_EQ(density_estimate(p, e_max, 30), 1.0);
  EXPECT_DOUBLE_EQ(density_estimate(p, e_max, 31), 1.0) << "saturates at 1";
  EXPECT_DOUBLE_EQ(density_estimate(p, 20.0, 5), 0.25) << "e_max is the caller's";
}

TEST(DensityEstimate, FixedReferenceUsesCref) {
  ControllerParams p;
  p.density = DensityMode::fixed_reference;
  p.c_ref = 8.0;
  EXPECT_DOUBLE_EQ(density_estimate(p, 30.0, 0), 0.0);
  EXPECT_DOUBLE_EQ(density_estimate(p, 30.0, 2), 0.25);
  EXPECT_DOUBLE_EQ(density_estimate(p, 30.0, 6), 0.75);
  EXPECT_DOUBLE_EQ(density_estimate(p, 30.0, 8), 1.0);
  EXPECT_DOUBLE_EQ(density_estimate(p, 30.0, 20), 1.0);
}

TEST(LeaveProbability, MatchesThetaOverOnePlusRhoDSquared) {
  EXPECT_DOUBLE_EQ(leave_probability(1.0, 600.0, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(leave_probability(1.0, 600.0, 1.0), 1.0 / 601.0);
  EXPECT_DOUBLE_EQ(leave_probability(1.0, 600.0, 0.5), 1.0 / 151.0);  // 1/(1 + 600·0.25)
  EXPECT_DOUBLE_EQ(leave_probability(0.4, 100.0, 0.1), 0.4 / 2.0);    // 0.4/(1 + 100·0.01)
  EXPECT_DOUBLE_EQ(leave_probability(0.0, 600.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(leave_probability(0.7, 0.0, 1.0), 0.7) << "ρ = 0: density plays no part";
}

TEST(LeaveProbability, AloneWithThetaHalfHalfTheRobotsLeaveAtTheFirstDecision) {
  // N independent lone robots (seeds 1..N), θ = 0.5, D = 0 so Q = 0.5. The share that leaves
  // at its first decision is binomial: within 4σ = 4·√(0.25/N) of 0.5.
  constexpr int kRuns = 2000;
  long left = 0;
  for (int run = 0; run < kRuns; ++run) {
    const World world = lone_world(/*theta=*/0.5);
    const std::uint64_t seed = derive_seed(2024, {static_cast<std::uint64_t>(run)});
    Rng prng(seed), rng(seed ^ 0x1234);
    Swarm w = make_swarm_on_resource(world, 0, 1, prng, rng);
    int guard = 0;
    while (w.decisions == 0 && ++guard < 5000) step(world, w, rng);
    ASSERT_EQ(w.decisions, 1) << "run " << run;
    left += w.leaves;
  }
  const double share = static_cast<double>(left) / kRuns;
  EXPECT_NEAR(share, 0.5, 4.0 * std::sqrt(0.25 / kRuns));
}

TEST(LeaveProbability, CrowdedRobotsSeeAHighDensity) {
  // 10 robots confined to the 0.25 m target collide often: the mean D per window is far above
  // that of 2 robots (docs/simulator.md: D ≈ 1 when the resource is crowded).
  const auto mean_d = [](int k) {
    Scenario sc = lone_world(0.0).scenario;
    sc.robots = k;
    Rng prng(31), rng(32);
    const World world = make_world(sc, prng);
    Swarm w = make_swarm_on_resource(world, 0, k, prng, rng);
    while (w.step < 10L * world.decision_steps) step(world, w, rng);
    return w.sum_density / static_cast<double>(w.decisions);
  };
  const double d2 = mean_d(2), d10 = mean_d(10);
  EXPECT_LT(d2, 0.3);
  EXPECT_GT(d10, 0.5);
  EXPECT_GT(d10, 2.0 * d2);
}

TEST(Calibration, TheDefaultDensityReferenceIsWhatTheGroupMeetsOnTheFullTarget) {
  // The paper: "If the resource is crowded, D ≈ 1". ControllerParams' default c_ref is the mean
  // of collision events per window that calibrate measures with the group of 10 on the 0.25 m
  // target; if the sensors or the controller change, this fails until the default is remeasured.
  const Scenario sc = figure4a_scenario();
  CalibrationOptions options;
  options.windows = 20;
  options.runs = 6;
  options.seed = 77;
  const std::vector<CalibrationRow> rows = calibrate(sc, options);
  const CalibrationRow& full = rows[9];
  ASSERT_EQ(full.resource, 0);
  ASSERT_EQ(full.robots, 10);
  // 120 windows whose events have sd ≈ 4.3: the mean is known to ±0.4 (1σ); allow 5 %.
  EXPECT_NEAR(full.mean_events, ControllerParams{}.c_ref, 0.05 * ControllerParams{}.c_ref);
  EXPECT_GT(full.mean_density, 0.8) << "D ≈ 1 on the crowded target in the default convention";
  EXPECT_LT(rows[10 + 9].mean_density, 0.6) << "the same group spread over the 0.45 m resource is not crowded";
}

TEST(Calibration, DGrowsWithTheRobotsConfinedToAResource) {
  // sim::calibrate: k = 1..N robots on each resource alone (θ = 0 while measuring).
  Scenario sc = figure4a_scenario();
  sc.robots = 6;
  CalibrationOptions options;
  options.windows = 4;
  options.runs = 2;
  const std::vector<CalibrationRow> rows = calibrate(sc, options);
  ASSERT_EQ(rows.size(), 12u) << "k = 1..6 on each of the two resources";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const CalibrationRow& r = rows[i];
    const int resource = i < 6 ? 0 : 1;
    const double radius = sc.resources[static_cast<std::size_t>(resource)].radius;
    EXPECT_EQ(r.resource, resource);
    EXPECT_EQ(r.radius, radius);
    EXPECT_EQ(r.robots, static_cast<int>(i % 6) + 1);
    EXPECT_GT(r.windows, 0);
    EXPECT_GE(r.mean_density, 0.0);
    EXPECT_LE(r.mean_density, 1.0);
    EXPECT_NEAR(r.robots_per_m2, r.robots / (std::numbers::pi * radius * radius), 1e-9);
    EXPECT_NEAR(r.leave_q, leave_probability(1.0, 600.0, r.mean_density), 1e-12) << "Q at the mean D, θ = 1, ρ = 600";
  }
  EXPECT_EQ(rows[0].mean_density, 0.0) << "alone on the target";
  EXPECT_EQ(rows[0].mean_events, 0.0);
  EXPECT_EQ(rows[6].mean_density, 0.0) << "alone on the large resource";
  EXPECT_GT(rows[5].mean_density, rows[1].mean_density) << "6 robots on the target meet more than 2";
  EXPECT_GT(rows[5].mean_density, rows[11].mean_density) << "6 robots are denser on the 0.25 m target than on 0.45 m";
  const std::string csv = calibration_to_csv(rows);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "resource,radius,robots,robots_per_m2,windows,mean_events,sd_events,mean_D,Q_at_mean_D");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 13);
}

}  // namespace
}  // namespace swarmtune::sim
