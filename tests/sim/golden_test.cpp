// The step loop's exact optimisations (results/history/PERFORMANCE.md) may only skip work that provably cannot change
// anything: every trace, every final pose bit and every statistic stays the same. These hashes
// were taken from the engine before those optimisations (main 2fe3ec5) over a fixed set of
// scenarios and seeds that exercise every branch of the loop: the two-robot-search paths (scan
// below 49 robots, cell lists above), both density conventions, a resource that appears late,
// noise off, and the crowded end state of a strong-aggregation controller.
//
// A change that alters numbers on purpose (another update order, float32, approximate trig) is
// not an exact optimisation: it must come with a test that its statistics match the old engine's
// within stated tolerances (none exists yet: no change so far has altered numbers) and new hashes
// here. To print the current hashes:
//   SWARMTUNE_PRINT_GOLDEN=1 ./build/tests/sim_tests --gtest_filter='Golden.*'

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "sim/readings.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace swarmtune::sim {
namespace {

// FNV-1a over raw bytes: any bit that differs changes the hash.
struct Hash {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  void bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < size; ++k) h = (h ^ p[k]) * 0x100000001b3ULL;
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
  template <class T>
  void values(const std::vector<T>& v) {
    bytes(v.data(), v.size() * sizeof(T));
  }
};

std::uint64_t run_hash(const Scenario& scenario, std::uint64_t seed) {
  Swarm final_swarm;
  std::vector<PlacedResource> placed;
  RunOptions options;
  options.final_swarm = &final_swarm;
  options.placed = &placed;
  const OccupancyTrace trace = simulate(scenario, seed, options);
  Hash hash;
  hash.values(trace.times);
  hash.values(trace.counts);
  for (const PlacedResource& p : placed) {
    hash.value(p.x);
    hash.value(p.y);
  }
  const Swarm& w = final_swarm;
  hash.values(w.x);
  hash.values(w.y);
  // Field by field, each over every robot (the bytes these hashes were taken over, when the
  // fields were arrays of their own).
  const auto field = [&](auto member) {
    for (const RobotState& r : w.robot) hash.value(r.*member);
  };
  field(&RobotState::c);
  field(&RobotState::s);
  field(&RobotState::state);
  field(&RobotState::motion);
  field(&RobotState::motion_left);
  field(&RobotState::decision_left);
  field(&RobotState::back_left);
  field(&RobotState::events);
  field(&RobotState::home);
  field(&RobotState::leaving);
  hash.value(w.decisions);
  hash.value(w.leaves);
  hash.value(w.sum_events);
  hash.value(w.sum_density);
  hash.value(w.robot_events);
  hash.value(w.wall_events);
  return hash.h;
}

// A shipped scenario on the present readings: the hashes are the present simulator's, which the
// shipped files ran before they named the calibrated readings (its preset gives them back).
Scenario shipped(const std::string& name) {
  Scenario s = load_scenario(std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/scenarios/" + name + ".toml");
  apply_readings(s, "present");
  return s;
}

struct Case {
  std::string name;
  Scenario scenario;
  std::uint64_t seed;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  const Scenario fig4a = figure4a_scenario();
  for (std::uint64_t seed = 1; seed <= 6; ++seed) out.push_back({"fig4a", fig4a, seed});

  Scenario events_max = fig4a;
  events_max.controller.density = DensityMode::events_max;
  events_max.controller.rho = 60.0;
  out.push_back({"fig4a_events_max", events_max, 7});

  Scenario crowded = fig4a;  // everyone ends on one resource and keeps meeting the others there
  crowded.controller.theta = 0.05;
  crowded.controller.rho = 1e6;
  out.push_back({"fig4a_crowded", crowded, 8});
  out.push_back({"fig4a_crowded", crowded, 9});

  Scenario quiet = fig4a;
  quiet.sensors.ir_noise = 0.0;
  out.push_back({"fig4a_noise_off", quiet, 10});

  out.push_back({"fig5_late_resource", shipped("fig5"), 11});

  Scenario table1 = shipped("table1_100");
  table1.duration = 900.0;
  out.push_back({"table1_100_900s", table1, 12});
  Scenario table1_crowded = table1;
  table1_crowded.controller.theta = 0.05;
  table1_crowded.controller.rho = 1e6;
  out.push_back({"table1_100_crowded", table1_crowded, 13});

  Scenario big = shipped("table1_100");  // 1000 robots at Table 1's density
  big.robots = 1000;
  big.arena_radius *= 3.1622776601683795;
  for (Resource& r : big.resources) r.radius *= 3.1622776601683795;
  big.duration = 60.0;
  out.push_back({"scaled_1000_60s", big, 14});

  // The calibrated readings (every command's default since the calibration): proximity
  // collisions counted in a pass of their own, by scan (10 robots) and by cells (100).
  Scenario calibrated = fig4a;
  apply_readings(calibrated, "calibrated");
  out.push_back({"fig4a_calibrated", calibrated, 15});
  out.push_back({"fig4a_calibrated", calibrated, 16});
  Scenario calibrated_crowded = calibrated;
  calibrated_crowded.controller.theta = 0.05;
  calibrated_crowded.controller.rho = 1e6;
  out.push_back({"fig4a_calibrated_crowded", calibrated_crowded, 17});
  Scenario calibrated_walls = calibrated;
  calibrated_walls.controller.count_walls = true;
  out.push_back({"fig4a_calibrated_walls", calibrated_walls, 18});
  Scenario table1_calibrated = table1;
  apply_readings(table1_calibrated, "calibrated");
  out.push_back({"table1_100_900s_calibrated", table1_calibrated, 19});
  return out;
}

// Taken from main 2fe3ec5 (before the issue-11 optimisations), in cases() order.
const std::vector<std::uint64_t> kGolden = {
    0x7dcd7da036ba2788ULL,  // fig4a seed 1
    0x6b935b51ea3ac379ULL,  // fig4a seed 2
    0x39e7fbf450d994b8ULL,  // fig4a seed 3
    0xc1e4349b968eece8ULL,  // fig4a seed 4
    0x18feec0c5c931f68ULL,  // fig4a seed 5
    0xc11f85e6755817e9ULL,  // fig4a seed 6
    0xecab956332d92dfeULL,  // fig4a_events_max seed 7
    0xc46c7e583db99347ULL,  // fig4a_crowded seed 8
    0x9d1c5a5bc73103e1ULL,  // fig4a_crowded seed 9
    0x9dc631ca9f8bed26ULL,  // fig4a_noise_off seed 10
    0x7384f5643023d0e4ULL,  // fig5_late_resource seed 11
    0xfb6ac50e4efe5f3bULL,  // table1_100_900s seed 12
    0xbc1e6b61f7145093ULL,  // table1_100_crowded seed 13
    0x22b6468c086eda80ULL,  // scaled_1000_60s seed 14
    // Added with the calibrated readings as the default (main after 1ebece7), before the
    // proximity count learnt to skip robots nobody can reach.
    0x4fbb2f4bcd08f9a9ULL,  // fig4a_calibrated seed 15
    0x344196d7ea470ee4ULL,  // fig4a_calibrated seed 16
    0x74b1396919df117bULL,  // fig4a_calibrated_crowded seed 17
    0xb00dd9a5edac3dc4ULL,  // fig4a_calibrated_walls seed 18
    0xd726a6e02be81130ULL,  // table1_100_900s_calibrated seed 19
};

TEST(Golden, EveryTraceAndFinalStateIsBitIdenticalToTheReferenceEngine) {
  const std::vector<Case> all = cases();
  if (std::getenv("SWARMTUNE_PRINT_GOLDEN")) {
    for (const Case& c : all)
      fmt::print("  0x{:016x}ULL,  // {} seed {}\n", run_hash(c.scenario, c.seed), c.name, c.seed);
    GTEST_SKIP() << "printed the current hashes";
  }
  ASSERT_EQ(kGolden.size(), all.size()) << "one hash per case";
  for (std::size_t k = 0; k < all.size(); ++k)
    EXPECT_EQ(run_hash(all[k].scenario, all[k].seed), kGolden[k])
        << all[k].name << " seed " << all[k].seed << " no longer runs bit-identically";
}

}  // namespace
}  // namespace swarmtune::sim
