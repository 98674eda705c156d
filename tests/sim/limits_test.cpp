// Times, sizes and speeds that overflowed a cast or an allocation are refused at
// validate() time, naming the field, the value and the largest allowed value; a scenario file
// that holds nothing, or is a directory, is refused rather than read as the defaults.

#include <climits>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "sim/scenario.h"
#include "sim/steps.h"
#include "tests/support/messages.h"

namespace swarmtune::sim {
namespace {

using test::message_of;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kResources = R"(
[[resources]]
radius = 0.25
target = true
[[resources]]
radius = 0.45
)";

std::string rejection(const std::string& text) {
  return message_of([&] { parse_scenario(text, "limits.toml"); });
}

TEST(CheckedSteps, ConvertsWhatFitsAndNamesTheFieldAndTheLargestValueOtherwise) {
  EXPECT_EQ(checked_steps("duration", 3600.0, 0.1), 36000);
  EXPECT_EQ(checked_steps("duration", static_cast<double>(kMaxSteps) * 0.5, 0.5), kMaxSteps);
  const std::string too_big = message_of([] { checked_steps("controller.back_timeout", 1e18, 0.1); });
  EXPECT_THAT(too_big, AllOf(HasSubstr("controller.back_timeout = 1e+18"), HasSubstr("107374182.4"),
                             HasSubstr("1073741824 control steps")));
  EXPECT_THAT(message_of([] { checked_steps("appears_at", -1.0, 0.1); }), HasSubstr("appears_at = -1"));
  EXPECT_THAT(message_of([] { checked_steps("appears_at", std::nan(""), 0.1); }), HasSubstr("appears_at = nan"));
  EXPECT_NE(message_of([] { checked_steps("x", 1.0, 0.0); }), "");
}

// 214748364.8 s is 2^31 steps of 0.1 s: the cast to int gave INT_MIN and the countdown overflowed.
TEST(ScenarioLimits, ControllerTimesPastTheStepCounterAreRefused) {
  for (const char* key : {"decision_period", "back_timeout", "mean_run_duration"}) {
    const std::string text = kResources + "[controller]\n" + key + " = 214748364.8\n";
    EXPECT_THAT(rejection(text), AllOf(HasSubstr(std::string("controller.") + key + " = 214748364.8"),
                                       HasSubstr("at most 1073741824 control steps")))
        << key;
  }
  // avoid_duration must also stay within decision_period; past the counter it is refused either way.
  EXPECT_THAT(rejection(kResources + "[controller]\ndecision_period = 214748364.8\navoid_duration = 214748364.8\n"),
              HasSubstr("at most 1073741824 control steps"));
  EXPECT_THAT(rejection(kResources + "[controller]\nmean_run_duration = 1e18\n"),
              HasSubstr("controller.mean_run_duration = 1e+18"));
}

TEST(ScenarioLimits, AppearanceAndSampleTimesPastTheStepCounterAreRefused) {
  EXPECT_THAT(rejection("[[resources]]\nradius = 0.25\nappears_at = 1e18\n"),
              AllOf(HasSubstr("resources[0].appears_at = 1e+18"), HasSubstr("107374182.4")));
  EXPECT_THAT(rejection("sample_period = 1e18\n" + kResources), HasSubstr("sample_period = 1e+18"));
}

TEST(ScenarioLimits, DurationWhoseTraceWouldNotFitInMemoryIsRefusedSayingWhatItNeeds) {
  const std::string message = rejection("duration = 1e9\n" + kResources);
  EXPECT_THAT(message,
              AllOf(HasSubstr("duration = 1000000000"), HasSubstr("32 GB up front"), HasSubstr("at most 1 GiB")));
  // A long run with a coarse trace is fine.
  EXPECT_EQ(rejection("duration = 1e7\nsample_period = 100\n" + kResources), "");
}

// The IR response is tabulated up to its last distance: [0, 1e300] overflowed the
// table's size (a heap overflow under ASan) and [0, 1e6] asked for 16 GB.
TEST(ScenarioLimits, ASensingRangePastTheArenasBoundIsRefused) {
  for (const char* range : {"1e300", "1e6", "35.5"}) {
    const std::string text = kResources + "[sensors]\nir_distance = [0.0, " + range + "]\nir_reading = [100.0, 0.0]\n";
    EXPECT_THAT(rejection(text), AllOf(HasSubstr("sensors.ir_distance[1]"),
                                       HasSubstr("the sensing range must be <= 1000 × robot.body_radius (35 m)")))
        << range;
  }
  EXPECT_EQ(rejection(kResources + "[sensors]\nir_distance = [0.0, 0.5]\nir_reading = [100.0, 0.0]\n"), "");
}

TEST(ScenarioLimits, ASamplePeriodLongerThanTheRunIsRefused) {
  EXPECT_THAT(rejection("duration = 60\nsample_period = 120\n" + kResources),
              HasSubstr("sample_period = 120: must be <= duration (60 s)"));
  EXPECT_EQ(rejection("duration = 60\nsample_period = 60\n" + kResources), "");
}

TEST(ScenarioLimits, ArenaOfMoreThanAThousandBodyRadiiIsRefusedAndTheRobotCountNeverWraps) {
  EXPECT_THAT(rejection("arena_radius = 1e6\n" + kResources),
              AllOf(HasSubstr("arena_radius = 1000000"), HasSubstr("1000 × robot.body_radius (35 m)")));
  EXPECT_THAT(rejection(kResources + "[robot]\nbody_radius = 1e-9\nwheel_base = 1e-9\n"),
              HasSubstr("arena_radius = 1"));
  EXPECT_EQ(robots_that_fit(1e6, 1e-9), INT_MAX);
  EXPECT_GT(robots_that_fit(1.0, 0.035), 0);
}

TEST(ScenarioLimits, SpeedThatMovesARobotMoreThanItsRadiusInOneStepIsRefused) {
  EXPECT_THAT(rejection(kResources + "[robot]\ncruise_speed = 1e160\nmax_wheel_speed = 1e160\n"),
              AllOf(HasSubstr("robot.cruise_speed = 1e+160"), HasSubstr("0.35")));
  EXPECT_EQ(rejection(kResources + "[robot]\ncruise_speed = 0.3\nmax_wheel_speed = 0.3\n"), "");
}

TEST(ScenarioLimits, ParserErrorsAreOneLine) {
  const std::string message = rejection("robots = [1,\n\n");
  EXPECT_THAT(message, HasSubstr("limits.toml"));
  EXPECT_THAT(message, Not(HasSubstr("\n")));
}

class ScenarioFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("swarmtune_limits_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(ScenarioFile, FileWithNoKeysIsRefusedNotRunAsTheDefaults) {
  const std::string path = (dir_ / "empty.toml").string();
  std::ofstream(path) << "# nothing here\n\n";
  EXPECT_THAT(message_of([&] { load_scenario(path); }), AllOf(HasSubstr("empty.toml"), HasSubstr("holds no keys")));
}

TEST_F(ScenarioFile, DirectoryGivenAsTheFileIsNamedAsADirectory) {
  EXPECT_THAT(message_of([&] { load_scenario(dir_.string()); }), HasSubstr("it is a directory"));
}

}  // namespace
}  // namespace swarmtune::sim
