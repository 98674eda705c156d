// The settings' declarations (sim/settings.h): docs/parameters.md holds the tables they generate,
// the searchable keys keep their documented order, and every declared key is read, written and
// checked through them.

#include "sim/settings.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/io.h"
#include "sim/scenario.h"

namespace swarmtune::sim {
namespace {

using ::testing::HasSubstr;

std::string rejection(const std::string& toml) {
  try {
    parse_scenario(toml + "\n[[resources]]\nradius = 0.25\ntarget = true\n", "t.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(Settings, DocsParametersHoldsTheGeneratedTables) {
  const std::string path = std::string(SWARMTUNE_SOURCE_DIR) + "/docs/parameters.md";
  const std::string text = read_file(path);
  EXPECT_EQ(with_generated_block(text, settings_markdown(), path), text)
      << "docs/parameters.md is stale: run swarmtune parameters --update docs/parameters.md";
}

TEST(Settings, TheGeneratedBlockNeedsItsMarkers) {
  EXPECT_THROW(with_generated_block("no markers here", "x", "doc.md"), std::invalid_argument);
  const std::string doc = "a\n" + std::string(kSettingsBegin) + "\nold\n" + std::string(kSettingsEnd) + "\nb\n";
  EXPECT_EQ(with_generated_block(doc, "new\n", "doc.md"),
            "a\n" + std::string(kSettingsBegin) + "\n\nnew\n\n" + std::string(kSettingsEnd) + "\nb\n");
}

TEST(Settings, SearchableKeysKeepTheirDocumentedOrder) {
  const std::vector<std::string_view> expected = {"theta",
                                                  "rho",
                                                  "decision_period",
                                                  "mean_run_duration",
                                                  "avoid_duration",
                                                  "back_timeout",
                                                  "c_ref",
                                                  "ir_threshold",
                                                  "ir_noise",
                                                  "ir_aperture_deg",
                                                  "cruise_speed",
                                                  "count_range",
                                                  "avoid_angle_min_deg",
                                                  "avoid_angle_max_deg",
                                                  "leave_per_second",
                                                  "count_walls"};
  EXPECT_EQ(setting_keys(), expected);
  EXPECT_TRUE(is_switch_key("leave_per_second"));
  EXPECT_TRUE(is_switch_key("count_walls"));
  EXPECT_FALSE(is_switch_key("theta"));
  EXPECT_TRUE(is_step_time_key("decision_period"));
  EXPECT_TRUE(is_step_time_key("avoid_duration"));
  EXPECT_TRUE(is_step_time_key("back_timeout"));
  EXPECT_FALSE(is_step_time_key("mean_run_duration"));
  EXPECT_FALSE(is_step_time_key("duration"));  // a step time, but not searchable
}

TEST(Settings, ASwitchSetsItsChoiceAndReadsBack) {
  Scenario s;
  apply_setting(s, "leave_per_second", 1.0);
  EXPECT_EQ(s.controller.leave_unit, LeaveUnit::per_second);
  EXPECT_EQ(setting_value(s, "leave_per_second"), 1.0);
  apply_setting(s, "count_walls", 1.0);
  EXPECT_TRUE(s.controller.count_walls);
  apply_setting(s, "cruise_speed", 0.05);
  EXPECT_EQ(s.robot.cruise_speed, 0.05);
  apply_setting(s, "ir_noise", 0.2);
  EXPECT_EQ(setting_value(s, "ir_noise"), 0.2);
  EXPECT_THROW(apply_setting(s, "count_walls", 0.5), std::invalid_argument);
  EXPECT_THROW(apply_setting(s, "density", 1.0), std::invalid_argument);  // declared, but not searchable
}

// Every declared number of every table is refused when it is not finite, naming its field:
// the check comes from the declaration, not from a line of validate() per setting.
template <class S>
void expect_each_number_checked(const SettingTable<S>& table, const std::string& prefix, const std::string& head) {
  for (const Setting<S>& s : table.settings) {
    if (!s.number) continue;
    const std::string key(s.key);
    const std::string field = prefix.empty() ? key : prefix + "." + key;
    const std::string toml = prefix.empty() ? key + " = nan\n" + head : head + "[" + prefix + "]\n" + key + " = nan\n";
    EXPECT_THAT(rejection(toml), HasSubstr(field + " = nan: must be a finite number")) << field;
  }
}

TEST(Settings, EveryDeclaredNumberIsCheckedFinite) {
  expect_each_number_checked(scenario_settings(), "", "");
  expect_each_number_checked(controller_settings(), "controller", "");
  expect_each_number_checked(robot_settings(), "robot", "");
  expect_each_number_checked(sensor_settings(), "sensors", "");
}

TEST(Settings, DeclaredBoundsGiveTheirMessages) {
  EXPECT_THAT(rejection("[sensors]\nir_aperture_deg = 0.5\n"),
              HasSubstr("sensors.ir_aperture_deg = 0.5: must be in [1, 90]"));
  EXPECT_THAT(rejection("[robot]\nwheel_base = 0\n"), HasSubstr("robot.wheel_base = 0: must be > 0"));
  EXPECT_THAT(rejection("placement_gap = -0.01\n"), HasSubstr("placement_gap = -0.01: must be >= 0"));
  EXPECT_THAT(rejection("control_step = 2\n"), HasSubstr("control_step = 2: must be in [0.0001, 1]"));
  EXPECT_THAT(rejection("[controller]\nleave_unit = \"minute\"\n"),
              HasSubstr("controller.leave_unit = \"minute\": must be \"decision\" (Q per decision) or \"second\" "
                        "(Q per second)"));
  EXPECT_THAT(rejection("initial_placement = \"middle\"\n"),
              HasSubstr("initial_placement = \"middle\": must be \"outside_resources\" or \"anywhere\""));
  Scenario s = figure4a_scenario();
  s.controller.density = static_cast<DensityMode>(7);
  try {
    validate(s);
    ADD_FAILURE() << "an enum value past its choices was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("controller.density = 7: must be events_max or fixed_reference"));
  }
}

TEST(Settings, AnUnknownKeyNamesTheNearestDeclaredOne) {
  EXPECT_THAT(rejection("[sensors]\nir_treshold = 30\n"), HasSubstr("did you mean 'ir_threshold'"));
  EXPECT_THAT(rejection("[robot]\ncruise_sped = 0.1\n"), HasSubstr("did you mean 'cruise_speed'"));
}

TEST(Settings, TheCalibrationReadingsAreWrittenOnlyWhenOneDiffers) {
  Scenario s = figure4a_scenario();
  EXPECT_THAT(scenario_to_toml(s), ::testing::Not(HasSubstr("leave_unit")));
  s.controller.avoid_angle_max_deg = 170.0;
  const std::string text = scenario_to_toml(s);
  EXPECT_THAT(text, HasSubstr("leave_unit = \"decision\"\ncount_range = 0\ncount_walls = false\n"
                              "avoid_angle_min_deg = 90\navoid_angle_max_deg = 170\n"));
  EXPECT_EQ(scenario_to_toml(parse_scenario(text, "round trip")), text);
}

// Every declared key is written, under its table's header, once the optional ones are present;
// a step time is a number (validate() reads it as one).
template <class S>
void expect_written(const SettingTable<S>& table, const std::string& text, const std::string& header) {
  const std::size_t at = header.empty() ? 0 : text.find(header);
  ASSERT_NE(at, std::string::npos) << header;
  for (const Setting<S>& s : table.settings) {
    std::string line = "\n";
    line += s.key;
    line += " = ";
    EXPECT_NE(text.find(line, at == 0 ? 0 : at - 1), std::string::npos) << s.key;
    if (s.step_time) {
      EXPECT_NE(s.number, nullptr) << s.key;
    }
  }
}

TEST(Settings, EveryDeclaredKeyIsWritten) {
  Scenario s = figure4a_scenario();
  s.resources[0].x = 0.3;
  s.resources[0].y = 0.0;
  s.controller.count_walls = true;  // the calibration readings are written too
  const std::string text = "\n" + scenario_to_toml(s);
  expect_written(scenario_settings(), text, "");
  expect_written(resource_settings(), text, "[[resources]]");
  expect_written(controller_settings(), text, "[controller]");
  expect_written(robot_settings(), text, "[robot]");
  expect_written(sensor_settings(), text, "[sensors]");
  EXPECT_EQ(scenario_to_toml(parse_scenario(text, "round trip")), text.substr(1));
}

}  // namespace
}  // namespace swarmtune::sim
