#include "fitness/protocol.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/io.h"
#include "sim/readings.h"

namespace swarmtune::fitness {
namespace {

// The message parse_protocol throws for `text`, or "" if it parses.
std::string error_of(const std::string& text) {
  try {
    parse_protocol(text, "test.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_CONTAINS(haystack, needle) EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)
#define ASSERT_CONTAINS(haystack, needle) ASSERT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

constexpr const char* kMinimal = R"(
name = "mini"
[scenario]
robots = 4
duration = 100.0
[[scenario.resources]]
radius = 0.25
target = true
[[variants]]
name = "only"
trials = 3
)";

TEST(PaperProtocol, HasThePapersSetup) {
  const Protocol p = paper_protocol();
  EXPECT_EQ(p.name, "paper");
  EXPECT_TRUE(p.common_random_numbers);
  EXPECT_EQ(p.choice.quorum, 0.5);
  EXPECT_EQ(p.choice.episode, EpisodeRule::longest);
  ASSERT_EQ(p.variants.size(), 2u);
  EXPECT_EQ(total_trials(p), 100);
  const char* names[] = {"larger", "smaller"};
  const double other[] = {0.3, 0.2};
  for (std::size_t i = 0; i < 2; ++i) {
    const Variant& v = p.variants[i];
    EXPECT_EQ(v.name, names[i]);
    EXPECT_EQ(v.trials, 50);
    const sim::Scenario& s = v.scenario;
    EXPECT_EQ(s.robots, 10);
    EXPECT_EQ(s.arena_radius, 1.0);
    EXPECT_EQ(s.duration, 3600.0);
    // The calibrated readings, with their controller: θ = 1 and ρ*.
    const sim::ReadingsPreset& calibrated = sim::readings_preset("calibrated");
    for (const auto& [key, value] : calibrated.settings) EXPECT_EQ(sim::setting_value(s, key), value) << key;
    EXPECT_EQ(s.controller.theta, 1.0);
    EXPECT_EQ(s.controller.rho, calibrated.value("rho"));
    EXPECT_EQ(s.controller.decision_period, 30.0);
    ASSERT_EQ(s.resources.size(), 2u);
    EXPECT_EQ(s.target_index(), 0);
    EXPECT_EQ(s.resources[0].radius, 0.25);
    EXPECT_EQ(s.resources[1].radius, other[i]);
    for (const sim::Resource& r : s.resources) {
      EXPECT_FALSE(r.x.has_value()) << "the paper's placement is random per trial";
      EXPECT_EQ(r.appears_at, 0.0);
    }
  }
}

TEST(PaperProtocol, ShippedFileIsTheBuiltInOne) {
  const std::string path = std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/protocols/paper.toml";
  EXPECT_EQ(sim::read_file(path), paper_protocol_toml());
  EXPECT_EQ(protocol_to_toml(load_protocol(path)), protocol_to_toml(paper_protocol()));
}

// The protocol every result before the calibration was made with: the paper's, every variant on
// the present readings with the paper's θ = 1, ρ = 600, and nothing else changed; the shipped
// file and paper_present_protocol() are the same.
TEST(PaperProtocol, PresentFileIsThePaperOneOnThePresentReadings) {
  const Protocol present =
      load_protocol(std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/protocols/paper_present.toml");
  EXPECT_EQ(protocol_to_toml(present), protocol_to_toml(paper_present_protocol()));
  const Protocol paper = paper_protocol();
  ASSERT_EQ(present.variants.size(), paper.variants.size());
  EXPECT_EQ(present.choice.quorum, paper.choice.quorum);
  for (std::size_t v = 0; v < paper.variants.size(); ++v) {
    const sim::Scenario& s = present.variants[v].scenario;
    EXPECT_EQ(s.controller.theta, 1.0);
    EXPECT_EQ(s.controller.rho, 600.0);
    for (std::string_view key : sim::setting_keys())
      if (key != "theta" && key != "rho")
        EXPECT_EQ(sim::setting_value(s, key), sim::setting_value(sim::Scenario{}, key)) << key;
    sim::Scenario expected = paper.variants[v].scenario;
    sim::apply_readings(expected, "present");
    expected.name = "paper_present/" + paper.variants[v].name;
    EXPECT_EQ(present.variants[v].trials, paper.variants[v].trials);
    EXPECT_EQ(sim::scenario_to_toml(s), sim::scenario_to_toml(expected)) << paper.variants[v].name;
  }
}

TEST(Protocol, WrittenOutItParsesBackToTheSameProtocol) {
  const Protocol p = paper_protocol();
  const std::string text = protocol_to_toml(p);
  const Protocol q = parse_protocol(text, "round trip");
  EXPECT_EQ(protocol_to_toml(q), text);
  EXPECT_EQ(q.variants[1].scenario.resources[1].radius, 0.2);
}

TEST(Protocol, VariantKeysOverrideTheBaseAndTablesMergeKeyByKey) {
  const Protocol p = parse_protocol(R"(
name = "merge"
common_random_numbers = false
[choice]
quorum = 0.6
episode = "first"
[scenario]
robots = 6
duration = 1200
[scenario.controller]
theta = 0.5
rho = 100.0
[[scenario.resources]]
radius = 0.25
target = true
[[variants]]
name = "base"
[[variants]]
name = "changed"
trials = 7
robots = 8
[variants.controller]
rho = 10.0
[[variants.resources]]
radius = 0.2
[[variants.resources]]
radius = 0.3
target = true
appears_at = 300.0
)",
                                    "merge.toml");
  EXPECT_EQ(p.name, "merge");
  EXPECT_FALSE(p.common_random_numbers);
  EXPECT_EQ(p.choice.quorum, 0.6);
  EXPECT_EQ(p.choice.episode, EpisodeRule::first);
  ASSERT_EQ(p.variants.size(), 2u);
  const sim::Scenario& a = p.variants[0].scenario;
  EXPECT_EQ(p.variants[0].trials, 50);  // the default
  EXPECT_EQ(a.robots, 6);
  EXPECT_EQ(a.duration, 1200.0);
  EXPECT_EQ(a.resources.size(), 1u);
  EXPECT_EQ(a.controller.theta, 0.5);
  EXPECT_EQ(a.name, "merge/base");
  const sim::Scenario& b = p.variants[1].scenario;
  EXPECT_EQ(p.variants[1].trials, 7);
  EXPECT_EQ(b.robots, 8);
  EXPECT_EQ(b.duration, 1200.0);
  EXPECT_EQ(b.controller.theta, 0.5);  // kept from the base
  EXPECT_EQ(b.controller.rho, 10.0);   // overridden
  ASSERT_EQ(b.resources.size(), 2u);   // replaced, not appended
  EXPECT_EQ(b.target_index(), 1);
  EXPECT_EQ(b.resources[1].appears_at, 300.0);
}

TEST(Protocol, MinimalProtocolParses) {
  const Protocol p = parse_protocol(kMinimal, "mini.toml");
  EXPECT_EQ(total_trials(p), 3);
  EXPECT_EQ(p.variants[0].scenario.robots, 4);
}

TEST(ProtocolValidation, UnknownTopLevelKeyIsNamed) {
  const std::string e = error_of(std::string(kMinimal) + "\n[extra]\nx = 1\n");
  EXPECT_CONTAINS(e, "test.toml");
  EXPECT_CONTAINS(e, "unknown key 'extra'");
}

TEST(ProtocolValidation, AnEvolveRunsTablesAreRefusedSayingWhereTheyBelong) {
  const std::string e = error_of(std::string(kMinimal) + "\n[ga]\npopulation = 8\n");
  EXPECT_CONTAINS(e, "test.toml");
  EXPECT_CONTAINS(e, "[ga]");
  EXPECT_CONTAINS(e, "swarmtune evolve");
  // The run-config reader takes the same text and leaves [ga] and [run] to ga/.
  const Protocol p = parse_run_protocol(std::string(kMinimal) + "\n[ga]\npopulation = 8\n[run]\nseed = 3\n", "c.toml");
  EXPECT_EQ(protocol_to_toml(p), protocol_to_toml(parse_protocol(kMinimal, "mini.toml")));
}

// A variant's name becomes a CSV column (landscape fitness_NAME) and an irace instance
// (NAME/TRIAL): one that would split either is refused, naming it.
TEST(ProtocolValidation, AVariantNameThatWouldBreakACsvHeaderIsRefused) {
  std::string text = kMinimal;
  const std::size_t at = text.find("\"only\"");
  for (const std::string& name :
       std::vector<std::string>{"a,b", "two\\nlines", "x/y", "quote'd", std::string(65, 'v')}) {
    std::string bad = text;
    bad.replace(at, 6, "\"" + name + "\"");
    const std::string e = error_of(bad);
    EXPECT_CONTAINS(e, "variants[0].name");
    EXPECT_CONTAINS(e, "use 1 to 64 letters, digits");
  }
  EXPECT_EQ(error_of(text), "");
  std::string fine = text;
  fine.replace(at, 6, "\"big-1.5_x\"");
  EXPECT_EQ(error_of(fine), "");
}

// A sample period past the run's end leaves one sample at t = 0: refused, not scored 0.
TEST(ProtocolValidation, ASamplePeriodLongerThanTheRunIsRefused) {
  std::string text = kMinimal;
  text.replace(text.find("duration = 100.0"), 16, "duration = 100.0\nsample_period = 200.0");
  const std::string e = error_of(text);
  EXPECT_CONTAINS(e, "sample_period = 200: must be <= duration (100 s)");
}

TEST(ReadableNumbers, WritesEveryFloatShortestAndKeepsEveryValue) {
  const std::string exact = protocol_to_toml(paper_present_protocol());
  ASSERT_CONTAINS(exact, "0.10000000000000001");  // toml++'s 17 digits, what this is for
  const std::string readable = readable_numbers(exact);
  EXPECT_EQ(readable.find("0.10000000000000001"), std::string::npos) << readable;
  EXPECT_CONTAINS(readable, "control_step = 0.1\n");
  EXPECT_CONTAINS(readable, "c_ref = 22.4\n");
  EXPECT_CONTAINS(readable, "ir_distance = [ 0, 0.005, 0.01, 0.015,");
  // The same protocol, value for value.
  EXPECT_EQ(protocol_to_toml(parse_protocol(readable, "readable")), exact);
  EXPECT_EQ(readable_numbers(readable), readable);
}

TEST(ReadableNumbers, LeavesStringsCommentsIntegersAndKeysAlone) {
  const std::string text =
      "name = '0.10000000000000001'\nx2 = 3\nnote = \"a \\\" 0.20000000000000001\"\n"
      "y = 0.30000000000000004 # 0.10000000000000001\nz = [ 1e-05, -2.5000000000000000e+22 ]\n"
      "w = 1.0\n[t.0]\n";
  EXPECT_EQ(readable_numbers(text),
            "name = '0.10000000000000001'\nx2 = 3\nnote = \"a \\\" 0.20000000000000001\"\n"
            "y = 0.30000000000000004 # 0.10000000000000001\nz = [ 1e-05, -2.5e+22 ]\n"
            "w = 1.0\n[t.0]\n");
}

TEST(ProtocolValidation, UnknownChoiceKeyIsNamed) {
  const std::string e = error_of(std::string(kMinimal) + "[choice]\nquorom = 0.5\n");
  EXPECT_CONTAINS(e, "unknown key 'choice.quorom'");
  EXPECT_CONTAINS(e, "quorum");  // lists what is allowed
}

TEST(ProtocolValidation, UnknownScenarioKeyInAVariantNamesKeyAndVariant) {
  const std::string e = error_of(std::string(kMinimal) + "robtos = 5\n");
  EXPECT_CONTAINS(e, "robtos");
  EXPECT_CONTAINS(e, "variant only");
}

TEST(ProtocolValidation, QuorumOutOfRangeNamesFieldAndValue) {
  const std::string e = error_of(std::string(kMinimal) + "[choice]\nquorum = 1.5\n");
  EXPECT_CONTAINS(e, "choice.quorum = 1.5");
  EXPECT_CONTAINS(e, "(0, 1)");
}

TEST(ProtocolValidation, BadEpisodeRuleNamesFieldAndValue) {
  const std::string e = error_of(std::string(kMinimal) + "[choice]\nepisode = \"median\"\n");
  EXPECT_CONTAINS(e, "choice.episode = \"median\"");
  EXPECT_CONTAINS(e, "longest");
}

TEST(ProtocolValidation, NonPositiveTrialsNamesVariantAndValue) {
  std::string text = kMinimal;
  text.replace(text.find("trials = 3"), 10, "trials = 0");
  const std::string e = error_of(text);
  EXPECT_CONTAINS(e, "variant only: trials = 0");
  EXPECT_CONTAINS(e, "[1, 1000000]");
}

TEST(ProtocolValidation, FractionalTrialsIsRejected) {
  std::string text = kMinimal;
  text.replace(text.find("trials = 3"), 10, "trials = 2.5");
  const std::string e = error_of(text);
  EXPECT_CONTAINS(e, "trials = 2.5");
  EXPECT_CONTAINS(e, "integer");
}

TEST(ProtocolValidation, WrongTypeIsNamed) {
  const std::string e = error_of("common_random_numbers = \"yes\"\n" + std::string(kMinimal));
  EXPECT_CONTAINS(e, "common_random_numbers = \"yes\"");
  EXPECT_CONTAINS(e, "true or false");
}

TEST(ProtocolValidation, MissingVariantsIsRejected) {
  const std::string e = error_of("name = \"x\"\n[scenario]\nrobots = 4\n");
  EXPECT_CONTAINS(e, "variants");
}

TEST(ProtocolValidation, DuplicateVariantNameIsRejected) {
  const std::string e = error_of(std::string(kMinimal) + "[[variants]]\nname = \"only\"\n");
  EXPECT_CONTAINS(e, "\"only\"");
  EXPECT_CONTAINS(e, "unique");
}

TEST(ProtocolValidation, VariantWithoutNameIsRejected) {
  const std::string e = error_of(std::string(kMinimal) + "[[variants]]\ntrials = 4\n");
  EXPECT_CONTAINS(e, "variants[1].name");
}

TEST(ProtocolValidation, VariantWithoutTargetIsRejected) {
  const std::string e =
      error_of(std::string(kMinimal) + "[[variants]]\nname = \"blind\"\n[[variants.resources]]\nradius = 0.2\n");
  EXPECT_CONTAINS(e, "variant blind");
  EXPECT_CONTAINS(e, "target");
}

TEST(ProtocolValidation, BadScenarioValueNamesVariantAndField) {
  const std::string e = error_of(std::string(kMinimal) + "arena_radius = -1.0\n");
  EXPECT_CONTAINS(e, "variant only");
  EXPECT_CONTAINS(e, "arena_radius");
  EXPECT_CONTAINS(e, "-1");
}

TEST(ProtocolValidation, TomlSyntaxErrorNamesSourceAndLine) {
  const std::string e = error_of("name = \"x\"\nquorum = = 2\n");
  EXPECT_CONTAINS(e, "test.toml:2");
}

TEST(Protocol, OverrideTrialsSetsEveryVariant) {
  Protocol p = paper_protocol();
  override_trials(p, 7);
  EXPECT_EQ(total_trials(p), 14);
  try {
    override_trials(p, 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_CONTAINS(e.what(), "trials = 0");
  }
}

TEST(ProtocolValidation, ValidateRejectsEmptyVariantList) {
  Protocol p = paper_protocol();
  p.variants.clear();
  try {
    validate(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_CONTAINS(e.what(), "variants");
  }
}

}  // namespace
}  // namespace swarmtune::fitness

namespace swarmtune::fitness {
namespace {

// 2,200 variants × 1,000,000 trials overflowed total_trials (an int) and printed a
// negative count per evaluation; the protocol is refused instead.
TEST(ProtocolLimits, TrialsPerEvaluationPastTenMillionAreRefused) {
  Protocol protocol = paper_protocol();
  const Variant base = protocol.variants.front();
  protocol.variants.clear();
  for (int v = 0; v < 11; ++v) {
    protocol.variants.push_back(base);
    protocol.variants.back().name = std::string(1, static_cast<char>('a' + v));
    protocol.variants.back().trials = 1'000'000;
  }
  std::string message;
  try {
    validate(protocol);
  } catch (const std::invalid_argument& e) {
    message = e.what();
  }
  EXPECT_CONTAINS(message, "11 variants");
  EXPECT_CONTAINS(message, "at most 10000000");
  protocol.variants.resize(10);
  EXPECT_NO_THROW(validate(protocol));
  EXPECT_EQ(total_trials(protocol), 10'000'000);
}

}  // namespace
}  // namespace swarmtune::fitness
