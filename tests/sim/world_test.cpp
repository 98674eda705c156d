// The step loop as a whole: hard discs (no overlap, nobody outside the arena, at every step) in
// dense swarms on both neighbour paths (all-pairs scan and cell lists), placement, and whole
// runs: the occupancy trace's shape and byte-for-byte determinism.

#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/neighbours.h"
#include "sim/rng.h"
#include "sim/scenario.h"
#include "sim/trace.h"
#include "tests/sim/swarm_setup.h"

namespace swarmtune::sim {
namespace {

constexpr double kGeomTol = 1e-9;  // m: the sweep stops a disc exactly at contact, up to rounding

struct LiveRun {
  World world;
  Swarm swarm;
  Rng rng;
};

LiveRun start(const Scenario& sc, std::uint64_t seed) {
  Rng placement(derive_seed(seed, {stream_id(Stream::placement)}));
  Rng rng(derive_seed(seed, {stream_id(Stream::robot)}));
  World world = make_world(sc, placement);
  Swarm swarm = make_swarm(world, placement, rng);
  return {std::move(world), std::move(swarm), rng};
}

// Closest pair distance and the largest centre radius; checked against the hard-disc bounds.
void expect_hard_discs(const World& world, const Swarm& w, long step) {
  const double r = world.scenario.robot.body_radius;
  const double reach = world.scenario.arena_radius - r;
  const std::size_t n = w.x.size();
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_TRUE(std::isfinite(w.x[i]) && std::isfinite(w.y[i])) << "robot " << i << " step " << step;
    ASSERT_LE(std::hypot(w.x[i], w.y[i]), reach + kGeomTol) << "robot " << i << " outside the arena at step " << step;
    for (std::size_t j = 0; j < i; ++j)
      ASSERT_GE(std::hypot(w.x[i] - w.x[j], w.y[i] - w.y[j]), 2.0 * r - kGeomTol)
          << "robots " << j << " and " << i << " overlap at step " << step;
  }
}

// `steps` control steps, checking the hard-disc invariants before the first and after every step.
void run_dense(const Scenario& sc, std::uint64_t seed, long steps, bool expect_grid) {
  LiveRun run = start(sc, seed);
  ASSERT_EQ(run.world.use_grid, expect_grid);
  expect_hard_discs(run.world, run.swarm, 0);
  long moved = 0;
  for (long k = 1; k <= steps; ++k) {
    const std::vector<double> x0 = run.swarm.x;
    step(run.world, run.swarm, run.rng);
    ASSERT_EQ(run.swarm.step, k);
    expect_hard_discs(run.world, run.swarm, k);
    if (::testing::Test::HasFatalFailure()) return;
    for (std::size_t i = 0; i < x0.size(); ++i) moved += x0[i] != run.swarm.x[i] ? 1 : 0;
  }
  // A swarm that froze would pass trivially: many robot-steps must move. (With the 10 cm
  // avoidance range a dense swarm spends most steps turning away from someone: 27 % of the
  // robot-steps of 50 robots in the 1 m arena move.)
  EXPECT_GT(static_cast<double>(moved), 0.15 * static_cast<double>(steps) * sc.robots);
  // And a dense swarm collides: avoidance triggered by robots must have happened.
  EXPECT_GT(run.swarm.robot_events, 0);
}

Scenario dense_figure4a(int robots) {
  Scenario sc = figure4a_scenario();  // target 0.25 m + large 0.45 m in the 1 m arena
  sc.robots = robots;
  sc.initial_placement = Placement::anywhere;
  return sc;
}

TEST(HardDiscs, FiftyRobotsInTheOneMetreArenaNeverOverlapNorLeave) {
  // 50 robots (> 48, so this is the cell-list path) for 4000 steps = 400 s.
  run_dense(dense_figure4a(50), 11, 4000, /*expect_grid=*/true);
}

TEST(HardDiscs, FortyEightRobotsOnTheAllPairsPathNeverOverlapNorLeave) {
  // 48 robots is the largest swarm scanned all-pairs (World::use_grid is false for ≤ 48).
  run_dense(dense_figure4a(48), 12, 4000, /*expect_grid=*/false);
}

TEST(HardDiscs, TwoHundredRobotsOnTheCellListPathNeverOverlapNorLeave) {
  Scenario sc = dense_figure4a(200);
  sc.arena_radius = 2.0;
  run_dense(sc, 13, 2000, /*expect_grid=*/true);
}

TEST(HardDiscs, UseGridOnlyForLargeSwarms) {
  Scenario sc = figure4a_scenario();
  Rng rng(1);
  sc.robots = 10;
  EXPECT_FALSE(make_world(sc, rng).use_grid);
  sc.robots = 48;
  EXPECT_FALSE(make_world(sc, rng).use_grid);
  sc.robots = 49;
  EXPECT_TRUE(make_world(sc, rng).use_grid);
  sc.robots = 200;
  sc.arena_radius = 2.0;
  const World big = make_world(sc, rng);
  EXPECT_TRUE(big.use_grid);
  // A cell must hold everything that can interact within one step (World's own derivation).
  EXPECT_GE(big.cell, big.interaction);
  EXPECT_NEAR(big.cell * big.grid_n, 2.0 * sc.arena_radius, 1e-12);
}

TEST(HardDiscs, NeighbourListsRunOnTheCellsAndReachNoFartherThanTheirBlock) {
  Scenario sc = figure4a_scenario();
  Rng rng(1);
  const World small = make_world(sc, rng);  // 10 robots: the scan, no lists
  EXPECT_FALSE(small.use_lists);
  EXPECT_EQ(small.list_steps, 0);
  sc.robots = 100;
  sc.arena_radius = 2.312;
  sc.resources[0].radius = 0.578;
  sc.resources[1].radius = 1.8 * 0.578;
  const World big = make_world(sc, rng);
  ASSERT_TRUE(big.use_lists);
  EXPECT_EQ(big.list_steps, 5);
  // Held for list_steps steps with half a step to spare, and inside the 5×5 block of cells.
  EXPECT_NEAR(big.list_reach, big.interaction + 2.0 * big.max_move * 5.5, 1e-12);
  EXPECT_LE(big.list_reach + big.max_move, 2.0 * big.cell);
  // The area bound on how many hard discs fit within the reach (plus one).
  const double r = sc.robot.body_radius;
  EXPECT_EQ(big.list_slots, static_cast<int>(std::floor((big.list_reach + r) * (big.list_reach + r) / (r * r))) + 1);
  EXPECT_FALSE(big.count_by_list);  // no proximity count on these readings
  sc.controller.count_range = 0.02;
  EXPECT_TRUE(make_world(sc, rng).count_by_list);
  // A denser grid of smaller cells: as many steps as the block holds, never more.
  sc.robots = 400;
  const World dense = make_world(sc, rng);
  ASSERT_TRUE(dense.use_lists);
  EXPECT_LE(dense.list_reach + dense.max_move, 2.0 * dense.cell);
  const double one_more = dense.interaction + 2.0 * dense.max_move * (dense.list_steps + 1.5);
  EXPECT_TRUE(dense.list_steps == 5 || one_more + dense.max_move > 2.0 * dense.cell);
}

TEST(HardDiscs, CellListsAndAllPairsScanGiveTheSameRun) {
  // The grid is an acceleration only: the same world stepped with use_grid off must produce
  // the same trajectories, bit for bit. Neighbour order differs between the paths, but it only
  // changes the order in which readings are summed, which moves nobody unless a sum lands within
  // an ulp of the threshold (never seen: 30 seeds × 3000 steps × 60 robots gave identical runs).
  Scenario sc = dense_figure4a(60);
  LiveRun a = start(sc, 21);
  LiveRun b = start(sc, 21);
  ASSERT_TRUE(a.world.use_grid);
  b.world.use_grid = false;
  for (long k = 1; k <= 1500; ++k) {
    step(a.world, a.swarm, a.rng);
    step(b.world, b.swarm, b.rng);
    for (std::size_t i = 0; i < a.swarm.x.size(); ++i) {
      ASSERT_EQ(a.swarm.x[i], b.swarm.x[i]) << "robot " << i << " step " << k;
      ASSERT_EQ(a.swarm.y[i], b.swarm.y[i]) << "robot " << i << " step " << k;
      ASSERT_EQ(a.swarm.robot[i].state, b.swarm.robot[i].state) << "robot " << i << " step " << k;
    }
  }
  EXPECT_EQ(a.swarm.robot_events, b.swarm.robot_events);
}

TEST(HardDiscs, CellListsKeptUpToDateEqualARebuildAfterEveryStep) {
  // update_grid moves only the robots that changed cell; its cells must be exactly the ones a
  // counting sort from scratch makes (each cell's robots in increasing order: the order in which
  // readings are summed). Also after robots jump across the arena between steps, as tests and
  // set-ups place them.
  Scenario sc = dense_figure4a(200);
  LiveRun run = start(sc, 5);
  ASSERT_TRUE(run.world.use_grid);
  Rng jumps(99);
  long changed = 0;
  for (long k = 1; k <= 600; ++k) {
    const std::vector<std::int32_t> cells_before = run.swarm.robot_cell;
    if (k % 100 == 0) {
      // Swap two robots' positions: both change cell (unless they share one) by many rows.
      const auto a = static_cast<std::size_t>(jumps.uniform() * 200.0);
      const auto b = static_cast<std::size_t>(jumps.uniform() * 200.0);
      std::swap(run.swarm.x[a], run.swarm.x[b]);
      std::swap(run.swarm.y[a], run.swarm.y[b]);
    }
    detail::update_grid(run.world, run.swarm);
    Swarm rebuilt = run.swarm;
    detail::build_grid(run.world, rebuilt);
    ASSERT_EQ(run.swarm.robot_cell, rebuilt.robot_cell) << "step " << k;
    ASSERT_EQ(run.swarm.cell_start, rebuilt.cell_start) << "step " << k;
    ASSERT_EQ(run.swarm.cell_items, rebuilt.cell_items) << "step " << k;
    for (std::size_t i = 0; i < cells_before.size(); ++i) changed += cells_before[i] != run.swarm.robot_cell[i];
    step(run.world, run.swarm, run.rng);
  }
  EXPECT_GT(changed, 200);  // the incremental path was exercised, not only the first build
}

// Sensing off (threshold out of reach), so nothing but the hard-disc sweep stops a straight run.
Scenario blind(int robots) {
  Scenario sc = figure4a_scenario();
  sc.resources.clear();
  sc.robots = robots;
  sc.sensors.ir_threshold = 1e9;
  return sc;
}

using test::hold_straight;

TEST(HardDiscs, ARunIntoAnotherRobotStopsExactlyAtContact) {
  Rng prng(1), rng(2);
  const World world(blind(2), {});
  Swarm w = make_swarm(world, prng, rng);
  const double r = world.scenario.robot.body_radius;
  hold_straight(w, 0, -0.3, 0.01, 0.0);  // heading +x, slightly off-centre: a glancing contact
  hold_straight(w, 1, 0.0, 0.0, 0.0);
  w.robot[1].motion = Motion::spin;  // robot 1 turns on the spot and never moves
  w.robot[1].motion_left = -1;
  w.robot[1].rc = std::cos(0.3);
  w.robot[1].rs = std::sin(0.3);
  for (int k = 0; k < 100; ++k) {
    step(world, w, rng);
    ASSERT_GE(std::hypot(w.x[0] - w.x[1], w.y[0] - w.y[1]), 2.0 * r - kGeomTol) << "step " << k;
  }
  EXPECT_EQ(w.x[1], 0.0);
  EXPECT_EQ(w.y[1], 0.0);
  // It came from 0.3 m at 0.01 m/step: after 100 steps it rests against robot 1.
  EXPECT_NEAR(std::hypot(w.x[0] - w.x[1], w.y[0] - w.y[1]), 2.0 * r, 1e-9);
  EXPECT_NEAR(w.y[0], 0.01, 1e-12) << "a blocked run stops, it does not slide";
}

TEST(HardDiscs, AGrazingRunAlongTheWallStaysInside) {
  // A robot resting against the wall (centre at R − r) that sets off almost tangentially, 0.1°
  // inward: its straight path is a chord that leaves the reachable disc again after
  // 2·(R − r)·sin(0.1°) ≈ 3.4 mm, well within one 10 mm step, so the sweep must stop it there.
  Rng prng(1), rng(2);
  const World world(blind(1), {});
  Swarm w = make_swarm(world, prng, rng);
  const double reach = world.scenario.arena_radius - world.scenario.robot.body_radius;
  const double inward = 0.1 * std::numbers::pi / 180.0;
  for (const double start : {reach, reach - 1e-12}) {
    // At (start, 0) the tangent is +y; turn it 0.1° toward the centre.
    hold_straight(w, 0, start, 0.0, 0.5 * std::numbers::pi + inward);
    step(world, w, rng);
    EXPECT_LE(std::hypot(w.x[0], w.y[0]), reach + kGeomTol)
        << "left the arena by " << std::hypot(w.x[0], w.y[0]) - reach << " m from centre radius " << start;
  }
}

TEST(HardDiscs, ARunIntoTheWallStopsExactlyAtTheWall) {
  Rng prng(1), rng(2);
  const World world(blind(1), {});
  Swarm w = make_swarm(world, prng, rng);
  const double reach = world.scenario.arena_radius - world.scenario.robot.body_radius;
  hold_straight(w, 0, 0.5, 0.2, 0.3);
  for (int k = 0; k < 200; ++k) {
    step(world, w, rng);
    ASSERT_LE(std::hypot(w.x[0], w.y[0]), reach + kGeomTol) << "step " << k;
  }
  EXPECT_NEAR(std::hypot(w.x[0], w.y[0]), reach, 1e-9);
}

TEST(Placement, RandomResourcesLieInsideTheArenaAndApart) {
  const Scenario sc = figure4a_scenario();
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    Rng rng(seed);
    const World world = make_world(sc, rng);
    ASSERT_EQ(world.resources.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      const PlacedResource& p = world.resources[i];
      EXPECT_EQ(p.radius, sc.resources[i].radius);
      EXPECT_EQ(p.target, sc.resources[i].target);
      EXPECT_LE(std::hypot(p.x, p.y) + p.radius, sc.arena_radius + 1e-12) << "seed " << seed;
    }
    const PlacedResource& a = world.resources[0];
    const PlacedResource& b = world.resources[1];
    EXPECT_GE(std::hypot(a.x - b.x, a.y - b.y), a.radius + b.radius + sc.placement_gap - 1e-12) << "seed " << seed;
  }
}

TEST(Placement, FixedResourcesKeepTheirPosition) {
  Scenario sc = figure4a_scenario();
  sc.resources[0].x = 0.5;
  sc.resources[0].y = -0.2;
  Rng rng(3);
  const World world = make_world(sc, rng);
  EXPECT_EQ(world.resources[0].x, 0.5);
  EXPECT_EQ(world.resources[0].y, -0.2);
  EXPECT_GE(std::hypot(world.resources[1].x - 0.5, world.resources[1].y + 0.2), 0.25 + 0.45 + sc.placement_gap - 1e-12);
}

TEST(Placement, RobotsStartApartOutsideTheResourcesInExplore) {
  Scenario sc = figure4a_scenario();
  sc.robots = 40;
  LiveRun run = start(sc, 5);
  const double r = sc.robot.body_radius;
  expect_hard_discs(run.world, run.swarm, 0);
  for (std::size_t i = 0; i < run.swarm.x.size(); ++i) {
    EXPECT_EQ(run.swarm.robot[i].state, State::explore);
    EXPECT_NEAR(std::hypot(run.swarm.robot[i].c, run.swarm.robot[i].s), 1.0, 1e-12);
    for (const PlacedResource& p : run.world.resources)
      EXPECT_GE(std::hypot(run.swarm.x[i] - p.x, run.swarm.y[i] - p.y), p.radius + r - 1e-12)
          << "robot " << i << " starts touching a resource";
  }
}

TEST(Placement, RobotsOnAResourceStartInsideItInStay) {
  const Scenario sc = figure4a_scenario();
  Rng placement(9), rng(10);
  const World world = make_world(sc, placement);
  const Swarm w = make_swarm_on_resource(world, 0, 12, placement, rng);
  ASSERT_EQ(w.x.size(), 12u);
  const PlacedResource& p = world.resources[0];
  expect_hard_discs(world, w, 0);
  for (std::size_t i = 0; i < w.x.size(); ++i) {
    EXPECT_EQ(w.robot[i].state, State::stay);
    EXPECT_EQ(w.robot[i].home, 0);
    EXPECT_EQ(w.robot[i].decision_left, world.decision_steps);
    EXPECT_LE(std::hypot(w.x[i] - p.x, w.y[i] - p.y), p.radius - sc.robot.body_radius + 1e-12);
  }
}

TEST(TraceCsv, WritesCountsAndTimesExactly) {
  OccupancyTrace t;
  t.robots = 3;
  t.resources = 1;
  t.times = {0.0, 0.5, 8323.0};
  t.counts = {3, 0, 2, 1, 0.5, 2.5};  // the ODE engine emits fractional expected counts
  EXPECT_EQ(trace_to_csv(t), "t,outside,r0\n0,3,0\n0.5,2,1\n8323,0.5,2.5\n");
}

TEST(TraceCsv, LongRunsKeepEveryDigitOfTheTime) {
  // Durations up to 1e9 s pass the CLI's --duration check; a trace row's time must still read
  // back as the sample's time, and rows must stay distinct.
  OccupancyTrace t;
  t.robots = 1;
  t.resources = 0;
  t.times = {999999.0, 1000000.0, 1000001.0, 123456.5};
  t.counts = {1, 1, 1, 1};
  const std::string csv = trace_to_csv(t);
  if (csv.find("1e+06") != std::string::npos || csv.find("123456.5") == std::string::npos) {
    FAIL() << "regression: sim/trace.cpp trace_to_csv() prints t with {:g} (6 significant digits): 1000000 and "
              "1000001 s both print as 1e+06 and 123456.5 s as 123456 or 123457; the same in "
              "sim/world.cpp poses_to_csv(). Got:\n"
           << csv;
  }
  EXPECT_EQ(csv, "t,outside\n999999,1\n1000000,1\n1000001,1\n123456.5,1\n");
}

TEST(Simulate, SameSeedGivesByteIdenticalTrace) {
  Scenario sc = figure4a_scenario();
  sc.duration = 600.0;
  const std::string a = trace_to_csv(simulate(sc, 42));
  const std::string b = trace_to_csv(simulate(sc, 42));
  const std::string c = trace_to_csv(simulate(sc, 43));
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c) << "a different seed must give a different run";
}

TEST(Simulate, SameSeedGivesIdenticalPosesAndFinalState) {
  Scenario sc = figure4a_scenario();
  sc.duration = 120.0;
  std::vector<PoseSample> pa, pb;
  Swarm fa, fb;
  RunOptions oa, ob;
  oa.pose_period = ob.pose_period = 1.0;
  oa.poses = &pa;
  ob.poses = &pb;
  oa.final_swarm = &fa;
  ob.final_swarm = &fb;
  simulate(sc, 7, oa);
  simulate(sc, 7, ob);
  EXPECT_EQ(poses_to_csv(pa), poses_to_csv(pb));
  EXPECT_EQ(fa.x, fb.x);
  EXPECT_EQ(fa.y, fb.y);
  ASSERT_EQ(fa.robot.size(), fb.robot.size());
  for (std::size_t i = 0; i < fa.robot.size(); ++i) EXPECT_EQ(fa.robot[i].state, fb.robot[i].state) << "robot " << i;
  // One pose per robot at t = 0, 1, ..., 120 s.
  EXPECT_EQ(pa.size(), 121u * 10u);
  EXPECT_EQ(fa.step, 1200);
}

TEST(Simulate, Figure4aTraceHasOneRowPerSampleAndConservesRobots) {
  const Scenario sc = figure4a_scenario();
  std::vector<PlacedResource> placed;
  RunOptions options;
  options.placed = &placed;
  const OccupancyTrace trace = simulate(sc, 1, options);
  ASSERT_EQ(trace.samples(), static_cast<std::size_t>(sc.duration / sc.sample_period) + 1);  // 3601
  EXPECT_EQ(trace.robots, 10);
  EXPECT_EQ(trace.resources, 2);
  EXPECT_EQ(trace.target, 0);
  EXPECT_EQ(trace.duration, 3600.0);
  ASSERT_EQ(trace.counts.size(), trace.samples() * 3);
  ASSERT_EQ(placed.size(), 2u);
  double on_resources = 0.0;
  for (std::size_t row = 0; row < trace.samples(); ++row) {
    ASSERT_NEAR(trace.times[row], static_cast<double>(row) * sc.sample_period, 1e-9) << "row " << row;
    double sum = 0.0;
    for (std::size_t col = 0; col < trace.columns(); ++col) {
      const double v = trace.counts[row * trace.columns() + col];
      ASSERT_EQ(v, std::floor(v)) << "robot counts are whole numbers";
      ASSERT_GE(v, 0.0);
      sum += v;
    }
    ASSERT_EQ(sum, 10.0) << "counts must sum to N in row " << row;
    on_resources += trace.on(row, 0) + trace.on(row, 1);
  }
  // The robots start outside the resources (row 0) and spend time on them over the hour.
  EXPECT_EQ(trace.outside(0), 10.0);
  EXPECT_GT(on_resources, 0.0);
  const std::string csv = trace_to_csv(trace);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,outside,r0,r1");
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), trace.samples() + 1);
}

TEST(Simulate, ASamplePeriodOffTheStepGridIsRejectedOrHonoured) {
  // sample_period = 0.25 s with 0.1 s steps: either validate() refuses it (naming the field) or
  // the trace is sampled every 0.25 s. Silently sampling every 0.3 s (lround(2.5) = 3 steps)
  // would break "rows = duration / sample_period + 1" and every fitness time derived from rows.
  Scenario sc = figure4a_scenario();
  sc.duration = 10.0;
  sc.sample_period = 0.25;
  bool rejected = false;
  try {
    validate(sc);
  } catch (const std::invalid_argument& e) {
    rejected = true;
    EXPECT_NE(std::string(e.what()).find("sample_period"), std::string::npos) << e.what();
  }
  if (rejected) return;
  const OccupancyTrace trace = simulate(sc, 1);
  if (trace.samples() != 41u) {
    FAIL() << "regression: sim/world.cpp World::World rounds steps_per_sample = lround(sample_period / dt) and "
              "sim/scenario.cpp validate() accepts a sample_period that is not a whole number of "
              "control steps: sample_period 0.25 s gives "
           << trace.samples() << " rows every " << trace.times[1]
           << " s instead of 41 rows every 0.25 s (same for decision_period, "
              "avoid_duration, back_timeout, appears_at)";
  }
  for (std::size_t row = 0; row < trace.samples(); ++row)
    EXPECT_NEAR(trace.times[row], 0.25 * static_cast<double>(row), 1e-9);
}

TEST(Simulate, AResourceThatAppearsLaterIsEmptyBeforeIt) {
  // Figure 5: the target appears at 300 s; before that nobody can be counted on it.
  Scenario sc = figure4a_scenario();
  sc.resources[0].appears_at = 300.0;
  sc.duration = 400.0;
  sc.robots = 20;
  const OccupancyTrace trace = simulate(sc, 4);
  ASSERT_EQ(trace.appears_at.size(), 2u);
  EXPECT_EQ(trace.appears_at[0], 300.0);
  for (std::size_t row = 0; row < trace.samples() && trace.times[row] < 300.0 - 1e-9; ++row)
    ASSERT_EQ(trace.on(row, 0), 0.0) << "t = " << trace.times[row];
}

TEST(World, SpinRateIsTheDifferentialDriveTwistOfWheelsAtMinusAndPlusCruiseSpeed) {
  // On the spot the wheels run at −v and +v (docs/simulator.md's on-the-spot turns); a
  // differential drive then turns at ω = (v_right − v_left) / wheel_base.
  Scenario sc = figure4a_scenario();
  sc.resources.clear();
  const World world(sc, {});
  const double v_left = -sc.robot.cruise_speed, v_right = sc.robot.cruise_speed;
  EXPECT_DOUBLE_EQ(world.spin_rate, (v_right - v_left) / sc.robot.wheel_base);
  EXPECT_DOUBLE_EQ(world.speed, sc.robot.cruise_speed);
}

}  // namespace
}  // namespace swarmtune::sim
