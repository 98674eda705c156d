#include "ga/config.h"

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace swarmtune::ga {
namespace {

std::string rejection(const GaConfig& config) {
  try {
    validate(config);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(GaConfig, PaperDefaultsAreValid) { EXPECT_NO_THROW(validate(GaConfig{})); }

struct BadCase {
  std::function<void(GaConfig&)> spoil;
  std::vector<std::string> message_has;  // the field, the value, the allowed range
};

TEST(GaConfig, EveryBadFieldIsRejectedWithFieldValueAndRange) {
  const std::vector<BadCase> cases = {
      {[](GaConfig& c) { c.population = 1; }, {"ga.population = 1", "[2, 1000000]"}},
      {[](GaConfig& c) { c.generations = 0; }, {"ga.generations = 0", "[1, "}},
      {[](GaConfig& c) { c.elite_fraction = -0.1; }, {"ga.elite_fraction = -0.1", "[0, 1)"}},
      {[](GaConfig& c) { c.elite_fraction = 0.995; }, {"ga.elite_fraction = 0.995", "clones 64 of 64"}},
      {[](GaConfig& c) { c.parent_fraction = 1.5; }, {"ga.parent_fraction = 1.5", "[0, 1]"}},
      {[](GaConfig& c) { c.parent_fraction = 0.001; }, {"ga.parent_fraction = 0.001", "no parent"}},
      {[](GaConfig& c) { c.mutation_probability = 1.2; }, {"ga.mutation_probability = 1.2", "[0, 1]"}},
      {[](GaConfig& c) { c.reinit_probability = -1; }, {"ga.reinit_probability = -1", "[0, 1]"}},
      {[](GaConfig& c) {
         c.mutation_probability = 0.8;
         c.reinit_probability = 0.3;
       },
       {"ga.reinit_probability = 0.3", "must be <= 1"}},
      {[](GaConfig& c) { c.sigma_theta = -0.1; }, {"ga.sigma_theta = -0.1", "[0, "}},
      {[](GaConfig& c) { c.sigma_rho_gene = std::nan(""); }, {"ga.sigma_rho_gene = nan"}},
      {[](GaConfig& c) { c.bounds.theta_min = -0.5; }, {"ga.bounds.theta_min = -0.5", "[0, 1]"}},
      {[](GaConfig& c) { c.bounds.theta_max = 2; }, {"ga.bounds.theta_max = 2", "[0, 1]"}},
      {[](GaConfig& c) { c.bounds.rho_gene_max = -1; }, {"ga.bounds.rho_gene_max = -1", "[0, 300]"}},
      {[](GaConfig& c) {
         c.rho_encoding = RhoEncoding::linear;
         c.bounds.rho_gene_min = -5;
       },
       {"ga.bounds.rho_gene_min = -5", "[0, "}},
      {[](GaConfig& c) { c.held_out_trials = 0; }, {"ga.held_out_trials = 0", "[1, "}},
      {[](GaConfig& c) { c.reevaluate_top = 65; }, {"ga.reevaluate_top = 65", "[1, 64]"}},
      {[](GaConfig& c) { c.hall_of_fame = 11; }, {"ga.hall_of_fame = 11", "[1, 10]"}},
  };
  for (const BadCase& bad : cases) {
    GaConfig config;
    bad.spoil(config);
    const std::string message = rejection(config);
    ASSERT_FALSE(message.empty()) << "accepted: " << bad.message_has.front();
    for (const std::string& part : bad.message_has)
      EXPECT_NE(message.find(part), std::string::npos) << "'" << message << "' lacks '" << part << "'";
  }
}

TEST(GaConfig, TomlRoundTripKeepsEveryField) {
  GaConfig c;
  c.population = 20;
  c.generations = 7;
  c.elite_fraction = 0.1;
  c.parent_fraction = 0.5;
  c.mutation_probability = 0.3;
  c.reinit_probability = 0.05;
  c.sigma_theta = 0.2;
  c.sigma_rho_gene = 0.7;
  c.rho_encoding = RhoEncoding::linear;
  c.bounds = {0.1, 0.9, 1.0, 1e6};
  c.held_out_trials = 40;
  c.reevaluate_top = 6;
  c.hall_of_fame = 3;
  const std::string text = to_toml(c);
  EXPECT_EQ(to_toml(parse_ga_config(text, "test")), text);
}

TEST(GaConfig, TomlWithUnknownKeyIsRejectedNamingIt) {
  try {
    parse_ga_config("[ga]\npopulaton = 10\n", "run.toml");
    FAIL() << "accepted a misspelt key";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("run.toml: unknown key ga.populaton"), std::string::npos) << e.what();
  }
}

TEST(GaConfig, TomlWithBadEncodingListsTheAllowedOnes) {
  try {
    parse_ga_config("[ga]\nrho_encoding = \"cubic\"\n", "run.toml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ga.rho_encoding = \"cubic\""), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("\"log10\", \"linear\""), std::string::npos);
  }
}

// Messages name what the user wrote: the value as given and the file, not a field the user never
// wrote (rho_gene_max = 308, sigma = inf) or "the wrong type".
TEST(GaConfig, RefusalsNameTheUsersOwnValueAndFile) {
  const auto refusal = [](const std::string& text, bool program = false) {
    try {
      parse_ga_config(text, "space.toml", program);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(refusal("[ga]\ngenerations = 1e11\n"),
            "space.toml: ga.generations = 100000000000.0: must be a whole number (no decimal point or exponent), at "
            "most 2147483647");
  EXPECT_EQ(refusal("[ga]\npopulation = 99999999999\n"),
            "space.toml: ga.population = 99999999999: must be a whole number (no decimal point or exponent), at most "
            "2147483647");
  EXPECT_EQ(refusal("[[parameters]]\nname = \"rho\"\nrange = [1.0, 1e308]\nscale = \"log\"\n"),
            "space.toml: parameters[0] (rho).range = [1, 1e+308]: rho must lie in [1e-300, 1e300]");
  EXPECT_EQ(refusal("[[parameters]]\nname = \"x\"\nrange = [-1e308, 1e308]\n", true),
            "space.toml: parameters[0] (x).range = [-1e+308, 1e+308]: hi - lo must be a finite number (below 1.8e308)");
  EXPECT_THAT(refusal("[ga]\npopulaton = 8\n"),
              ::testing::HasSubstr("unknown key ga.populaton (did you mean 'population'?)"));
}

}  // namespace
}  // namespace swarmtune::ga

namespace swarmtune::ga {
namespace {

const char* kProgramSpace =
    "[[parameters]]\nname = \"x\"\nrange = [-1.0, 1.0]\n\n"
    "[[parameters]]\nname = \"k\"\ntype = \"categorical\"\nchoices = [\"a\", \"b\"]\n";

TEST(GaDirection, MinimizeIsWrittenOnlyWhenSetAndReadsBack) {
  GaConfig program = parse_ga_config(kProgramSpace, "space.toml", /*program_names=*/true);
  EXPECT_EQ(program.direction, Direction::maximize);
  EXPECT_EQ(to_toml(program).find("direction"), std::string::npos);  // a maximised run's bytes as before
  program.direction = Direction::minimize;
  const std::string text = to_toml(program);
  EXPECT_THAT(text, ::testing::HasSubstr("direction = \"minimize\""));
  EXPECT_EQ(parse_ga_config(text, "config.toml", true).direction, Direction::minimize);
}

TEST(GaDirection, ThePapersProblemIsNotMinimisedAndAnUnknownWordIsRefused) {
  GaConfig paper;
  paper.direction = Direction::minimize;
  EXPECT_THAT(rejection(paper), ::testing::HasSubstr("ga.direction = \"minimize\": the paper's fitness is maximised"));
  try {
    parse_ga_config("[ga]\ndirection = \"down\"\n", "p.toml");
    ADD_FAILURE() << "not refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("p.toml: ga.direction = \"down\": allowed: \"maximize\""));
  }
}

TEST(GaDirection, OrientedNegatesAMinimisedValueExactlyAndIsItsOwnInverse) {
  fitness::Evaluation e;
  e.overall.fitness = 0.1 + 0.2;
  e.overall.ci_low = 0.25;
  e.overall.ci_high = 0.35;
  const fitness::Evaluation minus = oriented(e, Direction::minimize);
  EXPECT_EQ(minus.overall.fitness, -(0.1 + 0.2));
  EXPECT_EQ(minus.overall.ci_low, -0.35);  // the interval of the negation, bounds swapped
  EXPECT_EQ(minus.overall.ci_high, -0.25);
  const fitness::Evaluation back = oriented(minus, Direction::minimize);
  EXPECT_EQ(back.overall.fitness, e.overall.fitness);
  EXPECT_EQ(back.overall.ci_low, e.overall.ci_low);
  EXPECT_EQ(oriented(e, Direction::maximize).overall.fitness, e.overall.fitness);
}

TEST(GaInitial, PointsRoundTripThroughTomlByName) {
  GaConfig program = parse_ga_config(kProgramSpace, "space.toml", true);
  program.initial = {{0.5, 1.0}, {-1.0, 0.0}};
  const std::string text = to_toml(program);
  EXPECT_THAT(text, ::testing::HasSubstr("[[ga.initial]]"));
  EXPECT_THAT(text, ::testing::HasSubstr("k = \"b\""));
  EXPECT_EQ(parse_ga_config(text, "config.toml", true).initial, program.initial);
  // None: the [ga] table is what it was.
  EXPECT_EQ(to_toml(parse_ga_config(kProgramSpace, "space.toml", true)).find("initial"), std::string::npos);
}

TEST(GaInitial, APointOutsideTheSpaceIsRefusedNamingItsField) {
  const std::string bad = std::string("[[ga.initial]]\nx = 2.0\nk = \"a\"\n\n") + kProgramSpace;
  try {
    parse_ga_config(bad, "s.toml", true);
    ADD_FAILURE() << "not refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("s.toml: ga.initial[0]: x = 2: must be a number in its range [-1, 1]"));
  }
}

}  // namespace
}  // namespace swarmtune::ga
