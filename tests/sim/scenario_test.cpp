// Scenarios (sim/scenario.h): every bad field is rejected with a message naming the field and
// the value; the shipped scenario files parse; scenario_to_toml round-trips.

#include "sim/readings.h"
#include "sim/scenario.h"

#include <cmath>
#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/rng.h"
#include "sim/world.h"

namespace swarmtune::sim {
namespace {

using ::testing::HasSubstr;

// A valid scenario with fixed resources; tests append or replace lines.
const std::string kHead = R"(robots = 10
arena_radius = 1.0
duration = 100.0
)";
const std::string kTwoResources = R"(
[[resources]]
radius = 0.25
x = 0.4
y = 0.0
target = true

[[resources]]
radius = 0.3
x = -0.5
y = 0.1
)";

// The message of the std::invalid_argument that parsing `text` throws ("" if it does not throw,
// which the caller's HasSubstr then reports with the text).
std::string rejection(const std::string& text) {
  try {
    parse_scenario(text, "test.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(ScenarioParse, ValidScenarioParsesEveryField) {
  const Scenario s = parse_scenario(kHead + kTwoResources + R"(
[controller]
theta = 0.5
rho = 100
decision_period = 20.0
density = "fixed_reference"
c_ref = 12.5
[robot]
body_radius = 0.04
[sensors]
ir_noise = 0.0
)",
                                    "ok.toml");
  EXPECT_EQ(s.robots, 10);
  EXPECT_EQ(s.duration, 100.0);
  ASSERT_EQ(s.resources.size(), 2u);
  EXPECT_EQ(s.resources[0].radius, 0.25);
  ASSERT_TRUE(s.resources[0].x && s.resources[0].y);
  EXPECT_EQ(*s.resources[0].x, 0.4);
  EXPECT_TRUE(s.resources[0].target);
  EXPECT_FALSE(s.resources[1].target);
  EXPECT_EQ(s.target_index(), 0);
  EXPECT_EQ(s.controller.theta, 0.5);
  EXPECT_EQ(s.controller.rho, 100.0) << "an integer is accepted where a number is expected";
  EXPECT_EQ(s.controller.decision_period, 20.0);
  EXPECT_EQ(s.controller.density, DensityMode::fixed_reference);
  EXPECT_EQ(s.controller.c_ref, 12.5);
  EXPECT_EQ(s.robot.body_radius, 0.04);
  EXPECT_EQ(s.sensors.ir_noise, 0.0);
  EXPECT_EQ(s.control_step, 0.1) << "unset fields keep their defaults";
}

TEST(ScenarioParse, ResourcesWithoutPositionArePlacedAtRandom) {
  const Scenario s = parse_scenario(kHead + "[[resources]]\nradius = 0.2\n", "ok.toml");
  ASSERT_EQ(s.resources.size(), 1u);
  EXPECT_FALSE(s.resources[0].x.has_value());
  EXPECT_FALSE(s.resources[0].y.has_value());
  EXPECT_EQ(s.target_index(), -1);
}

// ---- rejections: each names the field and the value ----

TEST(ScenarioRejects, NegativeOrZeroResourceRadius) {
  const std::string neg = rejection(kHead + "[[resources]]\nradius = -0.1\n");
  EXPECT_THAT(neg, HasSubstr("resources[0].radius = -0.1"));
  EXPECT_THAT(neg, HasSubstr("must be > 0"));
  EXPECT_THAT(neg, HasSubstr("test.toml")) << "the message names the file";
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 0.2\n[[resources]]\nradius = 0.0\n"),
              HasSubstr("resources[1].radius = 0"));
}

TEST(ScenarioRejects, NegativeOrZeroArenaAndBodyRadius) {
  EXPECT_THAT(rejection("arena_radius = 0.0\n"), HasSubstr("arena_radius = 0: must be > 0"));
  EXPECT_THAT(rejection("arena_radius = -2.5\n"), HasSubstr("arena_radius = -2.5"));
  EXPECT_THAT(rejection("[robot]\nbody_radius = -0.035\n"), HasSubstr("robot.body_radius = -0.035"));
  EXPECT_THAT(rejection("duration = 0\n"), HasSubstr("duration = 0"));
}

TEST(ScenarioRejects, ResourceOutsideTheArena) {
  const std::string m = rejection(kHead + "[[resources]]\nradius = 0.25\nx = 0.9\ny = 0.0\n");
  EXPECT_THAT(m, HasSubstr("resources[0]"));
  EXPECT_THAT(m, HasSubstr("x 0.9, y 0, radius 0.25"));
  EXPECT_THAT(m, HasSubstr("outside the arena"));
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 1.5\n"), HasSubstr("resources[0].radius = 1.5"))
      << "a resource larger than the arena";
}

TEST(ScenarioRejects, OverlappingResources) {
  const std::string m = rejection(kHead + R"(
[[resources]]
radius = 0.25
x = 0.0
y = 0.0
[[resources]]
radius = 0.25
x = 0.3
y = 0.2
)");
  EXPECT_THAT(m, HasSubstr("resources[1]"));
  EXPECT_THAT(m, HasSubstr("x 0.3, y 0.2, radius 0.25"));
  EXPECT_THAT(m, HasSubstr("overlaps resources[0]"));
}

TEST(ScenarioRejects, UnknownKeys) {
  EXPECT_THAT(rejection(kHead + "robts = 10\n"), HasSubstr("robts = 10: unknown key"));
  EXPECT_THAT(rejection(kHead + "[controller]\nthetta = 0.5\n"), HasSubstr("controller.thetta = 0.5: unknown key"));
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 0.2\ncolour = \"red\"\n"),
              HasSubstr("resources[0].colour = \"red\": unknown key"));
  EXPECT_THAT(rejection(kHead + "[robot]\nmass = 0.2\n"), HasSubstr("robot.mass"));
  EXPECT_THAT(rejection(kHead + "[sensors]\nrange = 0.1\n"), HasSubstr("sensors.range"));
  EXPECT_THAT(rejection(kHead + "[physics]\ng = 9.8\n"), HasSubstr("physics"));
}

TEST(ScenarioRejects, MoreRobotsThanFit) {
  const std::string m = rejection("robots = 10000\narena_radius = 1.0\n");
  EXPECT_THAT(m, HasSubstr("robots = 10000"));
  EXPECT_THAT(m, HasSubstr("more robots than fit"));
  EXPECT_THAT(rejection("robots = 0\n"), HasSubstr("robots = 0: must be >= 1"));
  EXPECT_THAT(rejection("robots = -3\n"), HasSubstr("robots = -3"));
}

TEST(ScenarioRejects, NanAndInfiniteNumbers) {
  EXPECT_THAT(rejection("arena_radius = nan\n"), HasSubstr("arena_radius = nan: must be a finite number"));
  EXPECT_THAT(rejection("duration = inf\n"), HasSubstr("duration = inf: must be a finite number"));
  EXPECT_THAT(rejection("duration = -inf\n"), HasSubstr("duration = -inf"));
  EXPECT_THAT(rejection(kHead + "[controller]\ntheta = nan\n"), HasSubstr("controller.theta = nan"));
  EXPECT_THAT(rejection(kHead + "[controller]\nrho = inf\n"), HasSubstr("controller.rho = inf"));
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = nan\n"), HasSubstr("resources[0].radius = nan"));
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 0.2\nx = inf\ny = 0.0\n"), HasSubstr("resources[0].x = inf"));
  EXPECT_THAT(rejection(kHead + "[sensors]\nir_reading = [3700, nan, 0]\nir_distance = [0, 0.01, 0.02]\n"),
              HasSubstr("sensors.ir_reading[1] = nan"));
}

TEST(ScenarioRejects, MissingFile) {
  const std::string path = "/nonexistent/swarmtune/no_such_scenario.toml";
  try {
    load_scenario(path);
    FAIL() << "a missing file was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr(path));
    EXPECT_THAT(std::string(e.what()), HasSubstr("cannot be read"));
  }
}

TEST(ScenarioRejects, XWithoutY) {
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 0.2\nx = 0.1\n"), HasSubstr("resources[0].y = (missing)"));
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 0.2\ny = 0.1\n"), HasSubstr("resources[0].x = (missing)"));
}

TEST(ScenarioRejects, TwoTargets) {
  const std::string m =
      rejection(kHead + "[[resources]]\nradius = 0.2\ntarget = true\n[[resources]]\nradius = 0.3\ntarget = true\n");
  EXPECT_THAT(m, HasSubstr("resources.target = 2 targets"));
  EXPECT_THAT(m, HasSubstr("at most one"));
}

TEST(ScenarioRejects, ThetaOutsideZeroOne) {
  EXPECT_THAT(rejection(kHead + "[controller]\ntheta = 1.5\n"), HasSubstr("controller.theta = 1.5: must be in [0, 1]"));
  EXPECT_THAT(rejection(kHead + "[controller]\ntheta = -0.1\n"),
              HasSubstr("controller.theta = -0.1: must be in [0, 1]"));
  EXPECT_THAT(rejection(kHead + "[controller]\nrho = -1\n"), HasSubstr("controller.rho = -1: must be >= 0"));
}

TEST(ScenarioRejects, WrongTypes) {
  EXPECT_THAT(rejection("robots = \"ten\"\n"), HasSubstr("robots = \"ten\": must be a whole number"));
  EXPECT_THAT(rejection("robots = 10.5\n"), HasSubstr("robots = 10.5: must be a whole number"));
  EXPECT_THAT(rejection("arena_radius = \"big\"\n"), HasSubstr("arena_radius = \"big\": must be a number"));
  EXPECT_THAT(rejection("arena_radius = true\n"), HasSubstr("must be a number"));
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 0.2\ntarget = 1\n"),
              HasSubstr("resources[0].target = 1: must be true or false"));
  EXPECT_THAT(rejection("controller = 5\n"), HasSubstr("controller = 5: must be a table"));
  EXPECT_THAT(rejection("resources = 5\n"), HasSubstr("resources = 5: must be an array of tables"));
  EXPECT_THAT(rejection("name = 3\n"), HasSubstr("name = 3: must be a string"));
  EXPECT_THAT(rejection(kHead + "[controller]\ndensity = \"crowd\"\n"), HasSubstr("controller.density = \"crowd\""));
  EXPECT_THAT(rejection("initial_placement = \"corner\"\n"), HasSubstr("initial_placement = \"corner\""));
  EXPECT_THAT(rejection(kHead + "[sensors]\nir_distance = 0.1\n"),
              HasSubstr("sensors.ir_distance = 0.1: must be an array"));
}

TEST(ScenarioRejects, ABooleanWhereANumberBelongsIsQuotedAsWritten) {
  EXPECT_THAT(rejection("arena_radius = true\n"), HasSubstr("arena_radius = true: must be a number"));
  EXPECT_THAT(rejection(kHead + "[controller]\ntheta = false\n"), HasSubstr("controller.theta = false"));
}

TEST(ScenarioRejects, OtherFieldsOutOfRange) {
  EXPECT_THAT(rejection("sample_period = 0.05\n"), HasSubstr("sample_period = 0.05: must be >= control_step"));
  EXPECT_THAT(rejection("control_step = 0\n"), HasSubstr("control_step = 0"));
  EXPECT_THAT(rejection(kHead + "[[resources]]\nradius = 0.2\nappears_at = -1\n"),
              HasSubstr("resources[0].appears_at = -1"));
  EXPECT_THAT(rejection(kHead + "[controller]\nback_timeout = 0\n"), HasSubstr("controller.back_timeout = 0"));
  EXPECT_THAT(rejection(kHead + "[controller]\navoid_duration = 40\n"), HasSubstr("controller.avoid_duration = 40"));
  EXPECT_THAT(rejection(kHead + "[sensors]\nir_distance = [0, 0.02, 0.01]\nir_reading = [3, 2, 1]\n"),
              HasSubstr("sensors.ir_distance[2] = 0.01: distances must increase strictly"));
  EXPECT_THAT(rejection(kHead + "[sensors]\nir_reading = [1, 2]\n"), HasSubstr("sensors.ir_reading"));
  EXPECT_THAT(rejection(kHead + "[robot]\ncruise_speed = 0.2\n"), HasSubstr("robot.cruise_speed = 0.2"));
}

TEST(ScenarioRejects, TomlSyntaxErrorNamesTheLine) {
  const std::string m = rejection("robots = 10\narena_radius = = 1\n");
  EXPECT_THAT(m, HasSubstr("test.toml"));
  EXPECT_THAT(m, HasSubstr("line 2"));
}

TEST(ScenarioValidate, ChecksStructsBuiltInCode) {
  Scenario s = figure4a_scenario();
  EXPECT_NO_THROW(validate(s));
  s.resources[1].radius = -1.0;
  try {
    validate(s);
    FAIL() << "accepted a negative radius";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("resources[1].radius = -1"));
  }
}

// ---- shipped files and round trip ----

std::vector<std::filesystem::path> shipped_scenarios() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::filesystem::path(SWARMTUNE_SOURCE_DIR) / "experiments" / "scenarios"))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(ShippedScenarios, EveryFileParsesAndCanBePlaced) {
  const auto files = shipped_scenarios();
  ASSERT_GE(files.size(), 14u) << "fig4ab, fig5, the GA's two, Table 1's ten";
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(f.string()));
    EXPECT_FALSE(s.resources.empty());
    EXPECT_EQ(s.target_index() >= 0, true) << "every paper experiment names its target";
    Rng placement(1), rng(2);
    const World world = make_world(s, placement);
    const Swarm swarm = make_swarm(world, placement, rng);
    EXPECT_EQ(swarm.x.size(), static_cast<std::size_t>(s.robots));
  }
}

TEST(ShippedScenarios, Figure4abMatchesThePaper) {
  const Scenario s = load_scenario(std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/scenarios/fig4ab.toml");
  EXPECT_EQ(s.robots, 10);
  EXPECT_EQ(s.arena_radius, 1.0);
  EXPECT_EQ(s.duration, 3600.0);
  ASSERT_EQ(s.resources.size(), 2u);
  EXPECT_EQ(s.resources[0].radius, 0.25);
  EXPECT_TRUE(s.resources[0].target);
  EXPECT_EQ(s.resources[1].radius, 0.45);
  // On the default readings, with their controller (θ = 1, ρ*).
  const ReadingsPreset& readings = readings_preset(kDefaultReadings);
  for (const auto& [key, value] : readings.settings) EXPECT_EQ(setting_value(s, key), value) << key;
  EXPECT_EQ(s.controller.theta, 1.0);
  // The built-in default is the same experiment.
  const Scenario built_in = figure4a_scenario();
  EXPECT_EQ(built_in.resources.size(), 2u);
  EXPECT_EQ(built_in.resources[0].radius, 0.25);
  EXPECT_EQ(built_in.resources[1].radius, 0.45);
}

TEST(ScenarioToToml, RoundTripsEveryShippedScenario) {
  for (const auto& f : shipped_scenarios()) {
    SCOPED_TRACE(f.string());
    const Scenario s = load_scenario(f.string());
    const std::string once = scenario_to_toml(s);
    const std::string twice = scenario_to_toml(parse_scenario(once, "resolved.toml"));
    EXPECT_EQ(once, twice);
  }
}

TEST(ScenarioToToml, RoundTripsNonDefaultValuesExactly) {
  Scenario s = figure4a_scenario();
  s.name = "odd";
  s.robots = 17;
  s.arena_radius = 1.2345678901234567;
  s.duration = 1234.5;
  s.sample_period = 0.3;
  s.initial_placement = Placement::anywhere;
  s.resources[0].x = 0.1 + 0.2;  // 0.30000000000000004: shortest form must still read back exactly
  s.resources[0].y = -1.0 / 3.0;
  s.resources[1].appears_at = 300.0;
  s.controller.theta = 0.123;
  s.controller.rho = 1e9;
  s.controller.density = DensityMode::fixed_reference;
  s.controller.c_ref = 7.25;
  s.sensors.ir_noise = 0.0;
  validate(s);
  const std::string text = scenario_to_toml(s);
  const Scenario back = parse_scenario(text, "resolved.toml");
  EXPECT_EQ(scenario_to_toml(back), text);
  EXPECT_EQ(back.name, "odd");
  EXPECT_EQ(back.robots, 17);
  EXPECT_EQ(back.arena_radius, s.arena_radius);
  EXPECT_EQ(back.sample_period, 0.3);
  EXPECT_EQ(back.initial_placement, Placement::anywhere);
  ASSERT_TRUE(back.resources[0].x.has_value());
  EXPECT_EQ(*back.resources[0].x, 0.1 + 0.2);
  EXPECT_EQ(*back.resources[0].y, -1.0 / 3.0);
  EXPECT_FALSE(back.resources[1].x.has_value());
  EXPECT_EQ(back.resources[1].appears_at, 300.0);
  EXPECT_EQ(back.controller.rho, 1e9);
  EXPECT_EQ(back.controller.density, DensityMode::fixed_reference);
  EXPECT_EQ(back.controller.c_ref, 7.25);
  EXPECT_EQ(back.sensors.ir_distance, s.sensors.ir_distance);
  EXPECT_EQ(back.sensors.ir_reading, s.sensors.ir_reading);
}

TEST(ScenarioToToml, RoundTripsANameWithQuotesAndBackslashes) {
  Scenario s = figure4a_scenario();
  s.name = "fig \"4a\" C:\\runs";
  std::string text;
  Scenario back;
  try {
    text = scenario_to_toml(s);
    back = parse_scenario(text, "resolved.toml");
  } catch (const std::invalid_argument& e) {
    FAIL() << "regression: sim/scenario.cpp scenario_to_toml() writes name = \"{}\" without escaping, so a name "
              "with a quote or backslash gives TOML that does not parse: "
           << e.what();
  }
  EXPECT_EQ(back.name, s.name);
  EXPECT_EQ(scenario_to_toml(back), text);
}

}  // namespace
// Found by fuzz_scenario: a -0.0 (x, y, theta) was written "-0", which TOML reads as the integer 0,
// so the written form read back as "0", not as itself.
TEST(ScenarioToToml, ReadsMinusZeroAsZeroSoTheWrittenFormReadsBackAsItself) {
  const std::string text =
      "robots = 4\narena_radius = 0.5\nduration = 60\n[[resources]]\nradius = 0.1\nx = -0.0\ny = -0.0\n"
      "target = true\n[controller]\ntheta = -0.0\n";
  const Scenario s = parse_scenario(text, "minus_zero.toml");
  ASSERT_TRUE(s.resources[0].x.has_value());
  EXPECT_FALSE(std::signbit(*s.resources[0].x));
  EXPECT_FALSE(std::signbit(*s.resources[0].y));
  EXPECT_FALSE(std::signbit(s.controller.theta));
  const std::string once = scenario_to_toml(s);
  EXPECT_EQ(scenario_to_toml(parse_scenario(once, "resolved.toml")), once);
}

}  // namespace swarmtune::sim
