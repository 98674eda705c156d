// The readings the calibration searches (docs/calibration.md): Q's unit, what counts as a
// collision for D, the avoidance angle. Each is a scenario setting; at the present simulator's
// values nothing changes (the golden hashes in golden_test.cpp hold), and each does what its
// documentation says when it is set.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "sim/calibrate.h"
#include "sim/readings.h"
#include "sim/scenario.h"
#include "sim/world.h"
#include "tests/sim/swarm_setup.h"

namespace swarmtune::sim {
namespace {

using ::testing::HasSubstr;

std::string message_of(const Scenario& s) {
  try {
    validate(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// The state at the end of a whole run, with its statistics (decisions, leaves, events).
Swarm final_state(const Scenario& scenario, std::uint64_t seed) {
  Swarm end;
  RunOptions options;
  options.final_swarm = &end;
  simulate(scenario, seed, options);
  return end;
}

TEST(LeaveUnit, PerDecisionIsQItselfAndPerSecondIsTheChanceOverTheWindow) {
  for (double d : {0.0, 0.3, 1.0}) {
    EXPECT_EQ(decision_leave_probability(LeaveUnit::per_decision, 30.0, 1.0, 600.0, d),
              leave_probability(1.0, 600.0, d));
    const double q = leave_probability(1.0, 600.0, d);
    EXPECT_NEAR(decision_leave_probability(LeaveUnit::per_second, 30.0, 1.0, 600.0, d), 1.0 - std::exp(-30.0 * q),
                1e-15);
  }
  // ρ = 600 read per second: a crowded robot leaves a 30 s decision with probability ≈ 0.049, not 1/601.
  EXPECT_NEAR(decision_leave_probability(LeaveUnit::per_second, 30.0, 1.0, 600.0, 1.0), 0.0487, 1e-4);
  EXPECT_EQ(decision_leave_probability(LeaveUnit::per_second, 30.0, 0.0, 600.0, 0.0), 0.0) << "θ = 0 never leaves";
}

TEST(LeaveUnit, PerSecondLeavesMoreOftenThanPerDecisionOnACrowdedTarget) {
  Scenario decision = figure4a_scenario();
  Scenario second = decision;
  second.controller.leave_unit = LeaveUnit::per_second;
  const Swarm a = final_state(decision, 3), b = final_state(second, 3);
  ASSERT_GT(a.decisions, 100);
  ASSERT_GT(b.decisions, 100);
  EXPECT_GT(static_cast<double>(b.leaves) / static_cast<double>(b.decisions),
            2.0 * static_cast<double>(a.leaves) / static_cast<double>(a.decisions))
      << "per decision " << a.leaves << "/" << a.decisions << ", per second " << b.leaves << "/" << b.decisions;
}

TEST(Readings, ThePresentValuesAreNotWrittenSoOldFilesKeepTheirBytes) {
  const std::string present = scenario_to_toml(figure4a_scenario());
  EXPECT_THAT(present, ::testing::Not(HasSubstr("count_range")));
  EXPECT_THAT(present, ::testing::Not(HasSubstr("leave_unit")));
  Scenario s = figure4a_scenario();
  s.controller.count_range = 0.02;
  const std::string text = scenario_to_toml(s);
  for (const char* key : {"leave_unit = \"decision\"", "count_range = 0.02", "count_walls = false",
                          "avoid_angle_min_deg = 90", "avoid_angle_max_deg = 180"})
    EXPECT_THAT(text, HasSubstr(key));
  const Scenario back = parse_scenario(text, "readings.toml");
  EXPECT_EQ(back.controller.count_range, 0.02);
  EXPECT_EQ(scenario_to_toml(back), text);
}

TEST(Readings, TomlKeysParseAndBadValuesAreRefusedNamingTheField) {
  const std::string base = "[[resources]]\nradius = 0.25\ntarget = true\n[controller]\n";
  const Scenario s = parse_scenario(base +
                                        "leave_unit = \"second\"\ncount_range = 0.03\ncount_walls = true\n"
                                        "avoid_angle_min_deg = 45\navoid_angle_max_deg = 135\n",
                                    "r.toml");
  EXPECT_EQ(s.controller.leave_unit, LeaveUnit::per_second);
  EXPECT_EQ(s.controller.count_range, 0.03);
  EXPECT_TRUE(s.controller.count_walls);
  EXPECT_EQ(s.controller.avoid_angle_min_deg, 45.0);
  const auto refused = [&](const std::string& line) {
    try {
      parse_scenario(base + line, "r.toml");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(refused("leave_unit = \"hour\"\n"), HasSubstr("controller.leave_unit = \"hour\""));
  EXPECT_THAT(refused("count_range = 0.2\n"), HasSubstr("controller.count_range = 0.2: must be in [0, 0.1]"));
  EXPECT_THAT(refused("count_range = -0.01\n"), HasSubstr("controller.count_range"));
  EXPECT_THAT(refused("avoid_angle_min_deg = 200\n"), HasSubstr("controller.avoid_angle_min_deg = 200"));
  EXPECT_THAT(refused("avoid_angle_min_deg = 120\navoid_angle_max_deg = 100\n"),
              HasSubstr("controller.avoid_angle_max_deg = 100: must be >= controller.avoid_angle_min_deg (120)"));
  Scenario tiny = figure4a_scenario();
  tiny.robot.body_radius = 0.005;
  tiny.robot.wheel_base = 0.008;
  tiny.robot.cruise_speed = 0.04;
  tiny.robot.max_wheel_speed = 0.04;
  tiny.sensors.ground_offset = 0.004;
  tiny.controller.count_range = 0.1;
  EXPECT_THAT(message_of(tiny), HasSubstr("controller.count_range = 0.1: up to"));
}

TEST(Readings, SwitchesAreSettingsOfZeroOrOne) {
  Scenario s = figure4a_scenario();
  EXPECT_TRUE(is_switch_key("leave_per_second"));
  EXPECT_TRUE(is_switch_key("count_walls"));
  EXPECT_FALSE(is_switch_key("count_range"));
  apply_setting(s, "leave_per_second", 1.0);
  apply_setting(s, "count_walls", 1.0);
  apply_setting(s, "count_range", 0.02);
  EXPECT_EQ(s.controller.leave_unit, LeaveUnit::per_second);
  EXPECT_TRUE(s.controller.count_walls);
  EXPECT_EQ(setting_value(s, "leave_per_second"), 1.0);
  EXPECT_EQ(setting_value(s, "count_range"), 0.02);
  try {
    apply_setting(s, "count_walls", 0.5);
    FAIL() << "0.5 accepted for a switch";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("count_walls = 0.5: a switch, must be 0 or 1"));
  }
}

// Two robots at their resource, turning on the spot so that nothing but the test moves them.
struct Pair {
  Scenario scenario;
  Rng rng;
  World world;
  Swarm swarm;
  explicit Pair(double count_range, double ir_threshold = SensorParams{}.ir_threshold)
      : scenario([count_range, ir_threshold] {
          Scenario s = figure4a_scenario();
          s.resources[0].x = 0.0, s.resources[0].y = 0.0;
          s.resources[1].x = 0.5, s.resources[1].y = 0.5;
          s.resources[1].radius = 0.2;
          s.controller.count_range = count_range;
          s.sensors.ir_threshold = ir_threshold;
          s.controller.theta = 0.0;
          s.sensors.ir_noise = 0.0;
          return s;
        }()),
        rng(1),
        world(make_world(scenario, rng)),
        swarm(make_swarm_on_resource(world, 0, 2, rng, rng)) {
    for (std::size_t i = 0; i < 2; ++i) {
      test::hold_straight(swarm, i, i == 0 ? 0.0 : 0.09, 0.0, 0.5 * 3.14159265);
      swarm.robot[i].motion = Motion::turn;  // on the spot
      swarm.robot[i].motion_left = 100000;
      swarm.robot[i].rc = 1.0;
      swarm.robot[i].rs = 0.0;
      swarm.robot[i].events = 0;
    }
  }
};

TEST(ProximityCollisions, ARobotInRangeCountsOncePerApproach) {
  Pair p(0.03);  // centres 0.09 m apart: 0.02 m between the bodies, within 0.03
  ASSERT_GT(p.world.contact_slots, 0);
  step(p.world, p.swarm, p.rng);
  EXPECT_EQ(p.swarm.robot[0].events, 1);
  EXPECT_EQ(p.swarm.robot[1].events, 1);
  for (int k = 0; k < 20; ++k) step(p.world, p.swarm, p.rng);
  EXPECT_EQ(p.swarm.robot[0].events, 1) << "still in range: the same approach";
  p.swarm.x[1] = 0.15;  // 0.08 m between the bodies: out of range
  test::forget_skips(p.swarm);
  step(p.world, p.swarm, p.rng);
  EXPECT_EQ(p.swarm.robot[0].events, 1);
  p.swarm.x[1] = 0.09;  // back: a new approach
  test::forget_skips(p.swarm);
  step(p.world, p.swarm, p.rng);
  EXPECT_EQ(p.swarm.robot[0].events, 2);
  EXPECT_EQ(p.swarm.robot[1].events, 2);
}

// The count skips a robot nobody can reach yet (count_contacts' bound: two robots close in by at
// most 2·max_move a step). Two robots driving head-on at cruise speed, the fastest approach
// there is (avoidance only at contact), count their meeting at the same step as when every skip
// is forgotten before each step, and the skip did engage while they were far apart.
TEST(ProximityCollisions, TheSkipOfRobotsNobodyCanReachCountsEveryApproachAtItsStep) {
  const auto events_by_step = [](bool skips) {
    Pair p(0.03, 3000.0);
    test::hold_straight(p.swarm, 0, -0.2, 0.0, 0.0);
    test::hold_straight(p.swarm, 1, 0.2, 0.0, 3.14159265358979);
    std::vector<int> events;
    bool skipped = false;
    for (int k = 0; k < 30; ++k) {
      if (!skips) test::forget_skips(p.swarm);
      step(p.world, p.swarm, p.rng);
      skipped = skipped || p.swarm.count_quiet[0] > 0;
      events.push_back(p.swarm.robot[0].events + p.swarm.robot[1].events);
    }
    return std::make_pair(events, skipped);
  };
  const auto [with_skips, engaged] = events_by_step(true);
  const auto without = events_by_step(false).first;
  EXPECT_TRUE(engaged) << "0.4 m apart, the count should have skipped them";
  EXPECT_EQ(with_skips, without);
  EXPECT_EQ(with_skips.back(), 2) << "they met once, each counting the other";
  EXPECT_EQ(with_skips.front(), 0);
}

TEST(ProximityCollisions, BeyondTheRangeNothingCountsAndAvoidanceNoLongerCounts) {
  Pair p(0.01);  // 0.02 m between the bodies: beyond 0.01
  for (int k = 0; k < 20; ++k) step(p.world, p.swarm, p.rng);
  EXPECT_EQ(p.swarm.robot[0].events, 0);
  // With proximity counting an avoidance manoeuvre is no collision: a long run counts only
  // approaches, and fewer of them than the manoeuvres the present reading counts.
  Scenario present = figure4a_scenario(), proximity = present;
  proximity.controller.count_range = 0.005;
  const Swarm a = final_state(present, 5), b = final_state(proximity, 5);
  ASSERT_GT(a.decisions, 0);
  ASSERT_GT(b.decisions, 0);
  EXPECT_LT(b.sum_events / static_cast<double>(b.decisions), a.sum_events / static_cast<double>(a.decisions));
}

TEST(AvoidanceAngle, TheTurnStaysWithinTheGivenRange) {
  // A robot driving at the wall turns away by an angle in [min, max]: with min = max = 45° every
  // avoidance turn is exactly 45°.
  Scenario s = figure4a_scenario();
  s.controller.avoid_angle_min_deg = 45.0;
  s.controller.avoid_angle_max_deg = 45.0;
  s.sensors.ir_noise = 0.0;
  s.resources.clear();  // no state changes: the robot only explores
  Rng rng(2);
  const World world = make_world(s, rng);
  Swarm w = make_swarm(world, rng, rng);
  test::hold_straight(w, 0, 0.9, 0.0, 0.0);  // heading straight at the wall, 0.065 m away
  for (std::size_t i = 1; i < w.x.size(); ++i) w.x[i] = -0.5 + 0.08 * static_cast<double>(i), w.y[i] = -0.6;
  int guard = 0;
  while (w.robot[0].motion != Motion::avoid && ++guard < 50) step(world, w, rng);
  ASSERT_EQ(w.robot[0].motion, Motion::avoid);
  const double before = std::atan2(w.robot[0].s, w.robot[0].c);
  while (w.robot[0].motion == Motion::avoid) step(world, w, rng);
  const double turned =
      std::fabs(std::remainder(std::atan2(w.robot[0].s, w.robot[0].c) - before, 2.0 * 3.141592653589793));
  // The heading read at the manoeuvre's first step already includes one step of the turn.
  EXPECT_NEAR(turned, 45.0 / 180.0 * 3.141592653589793 * (world.avoid_steps - 1) / world.avoid_steps, 1e-9);
}

// ---- Named sets of readings (sim/readings.h) ----

TEST(ReadingsPreset, PresentIsTheStructDefaultsAndEveryPresetFixesTheSameSettings) {
  const Scenario defaults;
  const ReadingsPreset* present = find_readings_preset("present");
  ASSERT_NE(present, nullptr);
  for (const auto& [key, value] : present->settings) EXPECT_EQ(setting_value(defaults, key), value) << key;
  // Every preset names the same settings, so applying one over another gives the one.
  for (const ReadingsPreset& preset : readings_presets()) {
    ASSERT_EQ(preset.settings.size(), present->settings.size()) << preset.name;
    for (std::size_t i = 0; i < preset.settings.size(); ++i) {
      EXPECT_EQ(preset.settings[i].first, present->settings[i].first) << preset.name;
      EXPECT_TRUE(is_setting_key(preset.settings[i].first)) << preset.settings[i].first;
    }
    Scenario s = figure4a_scenario();
    apply_readings(s, preset.name);
    EXPECT_NO_THROW(validate(s)) << preset.name;
    apply_readings(s, "present");
    for (std::string_view key : setting_keys()) EXPECT_EQ(setting_value(s, key), setting_value(defaults, key)) << key;
  }
  EXPECT_EQ(readings_names(), "\"present\", \"calibrated\"");
}

TEST(ReadingsPreset, AFileChoosesOneAndItsOwnKeysStillWin) {
  const std::string base = "[[resources]]\nradius = 0.25\ntarget = true\n";
  const Scenario calibrated = parse_scenario("readings = \"calibrated\"\n" + base, "r.toml");
  const ReadingsPreset& preset = *find_readings_preset("calibrated");
  for (const auto& [key, value] : preset.settings) EXPECT_EQ(setting_value(calibrated, key), value) << key;
  EXPECT_GT(calibrated.controller.count_range, 0.0) << "the calibrated readings count collisions by proximity";
  const Scenario own = parse_scenario("readings = \"calibrated\"\n" + base + "[controller]\nrho = 100\n", "r.toml");
  EXPECT_EQ(own.controller.rho, 100.0);
  EXPECT_EQ(own.sensors.ir_threshold, calibrated.sensors.ir_threshold);
  // The resolved scenario written out reads back to the same values without the preset's name.
  const Scenario again = parse_scenario(scenario_to_toml(calibrated), "again.toml");
  for (std::string_view key : setting_keys())
    EXPECT_EQ(setting_value(again, key), setting_value(calibrated, key)) << key;
  const auto refused = [&](const std::string& text) {
    try {
      parse_scenario(text, "r.toml");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(refused("readings = \"fitted\"\n" + base),
              AllOf(HasSubstr("r.toml"), HasSubstr("readings"), HasSubstr("fitted"), HasSubstr("\"present\"")));
  EXPECT_THAT(refused("readings = 2\n" + base), AllOf(HasSubstr("readings"), HasSubstr("must be a string")));
  Scenario scratch;
  try {
    apply_readings(scratch, "fitted", "--readings");
    ADD_FAILURE() << "an unknown preset was applied";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("--readings = \"fitted\""), HasSubstr("\"calibrated\"")));
  }
  EXPECT_EQ(scratch.controller.rho, Scenario{}.controller.rho) << "nothing applied from a refused name";
  // The controller a preset's figures are run with, read without applying it.
  EXPECT_EQ(preset.value("theta"), calibrated.controller.theta);
  EXPECT_EQ(preset.value("rho"), calibrated.controller.rho);
  EXPECT_THROW(preset.value("no_such_reading"), std::logic_error);
}

// The calibrated c_ref is what its readings count on the crowded target: 10 robots kept on the
// 0.25 m resource (θ = 0) count c_ref events per 30 s window, within 10 % (fit-sim measured it
// with the group filling the resource from outside, calibrate() places it there; 3 runs × 20
// windows, seed 1). A c_ref or a reading copied wrongly into the preset fails this: the present
// c_ref (22.4) is 21 % above what these readings count.
TEST(ReadingsPreset, CalibratedCRefIsWhatItsReadingsCountOnTheCrowdedTarget) {
  Scenario s = figure4a_scenario();
  s.resources.resize(1);  // the 0.25 m target alone
  ASSERT_TRUE(s.resources[0].target);
  apply_readings(s, "calibrated");
  CalibrationOptions options;
  options.seed = 1;
  const std::vector<CalibrationRow> rows = calibrate(s, options);
  const auto crowded = std::find_if(rows.begin(), rows.end(), [](const CalibrationRow& r) { return r.robots == 10; });
  ASSERT_NE(crowded, rows.end());
  EXPECT_NEAR(crowded->mean_events, s.controller.c_ref, 0.1 * s.controller.c_ref);
}

}  // namespace
}  // namespace swarmtune::sim
