// A damaged checkpoint is refused field by field, naming the file and the field, before
// anything is cut or overwritten; a resume never deletes the previous answer before it has a new
// one; a stop request ends the held-out phase too, and the resume gives the same bytes.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "ga/run.h"
#include "sim/checksum.h"
#include "sim/io.h"
#include "tests/ga/fake_objective.h"
#include "tests/support/cli.h"

namespace swarmtune::ga {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;
using ::testing::AllOf;
using ::testing::HasSubstr;

class Checkpoint : public swarmtune::test::TempDirTest {
 protected:
  Checkpoint() : TempDirTest("swarmtune_ckpt_") {}
};

RunSpec spec_for(const std::string& out, int generations = 6) {
  RunSpec spec;
  spec.ga.population = 8;
  spec.ga.generations = generations;
  spec.ga.held_out_trials = 20;
  spec.ga.reevaluate_top = 4;
  spec.ga.hall_of_fame = 2;
  spec.seed = 99;
  spec.out_dir = out;
  spec.protocol_toml = "name = \"fake\"\n";
  return spec;
}

RunOutcome run(const RunSpec& spec, const RunHooks& hooks = {}) {
  return run_evolution(spec, testing::fake_objective(20, 1), testing::fake_objective(100, 2), hooks);
}

RunSpec resumed(RunSpec spec) {
  spec.resume = true;
  return spec;
}

std::string file(const std::string& d, const char* name) { return sim::read_file((fs::path(d) / name).string()); }

Json load(const std::string& d) { return Json::parse(file(d, "checkpoint.json")); }

// Writes `j` as the checkpoint with a correct checksum, as a damaged-but-consistent file would be.
void store(const std::string& d, Json j) {
  j.erase("checksum");
  j["checksum"] = sim::checksum(j.dump(1));
  std::ofstream((fs::path(d) / "checkpoint.json").string(), std::ios::trunc) << j.dump(1) << "\n";
}

std::string refusal(const RunSpec& spec) {
  try {
    run(spec);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// A finished 6-generation run, then one edit to its checkpoint; the resume must refuse it.
std::string refusal_after(const std::string& d, const std::function<void(Json&)>& edit) {
  run(spec_for(d));
  Json j = load(d);
  edit(j);
  store(d, j);
  return refusal(resumed(spec_for(d)));
}

TEST_F(Checkpoint, EmptyLastTopAtTheEndIsRefusedNotDereferenced) {
  EXPECT_THAT(refusal_after(dir("a"), [](Json& j) { j["last_top"] = Json::array(); }),
              AllOf(HasSubstr("checkpoint.json is damaged"), HasSubstr("last_top = []")));
}

TEST_F(Checkpoint, EmptyOrWrongSizedPopulationIsRefused) {
  EXPECT_THAT(refusal_after(dir("a"), [](Json& j) { j["population"] = Json::array(); }),
              AllOf(HasSubstr("population = []"), HasSubstr("population = 8")));
  EXPECT_THAT(refusal_after(dir("b"), [](Json& j) { j["population"].erase(0); }), HasSubstr("population = 8"));
}

TEST_F(Checkpoint, GeneOutsideTheBoundsIsRefused) {
  EXPECT_THAT(refusal_after(dir("a"), [](Json& j) { j["population"][3][0] = 5.0; }),
              AllOf(HasSubstr("population[3] = [5.0,"), HasSubstr("theta in [0, 1]")));
  EXPECT_THAT(refusal_after(dir("b"), [](Json& j) { j["last_top"][0]["genotype"][1] = 12.0; }),
              HasSubstr("last_top[0].genotype"));
}

TEST_F(Checkpoint, NonIntegerNegativeOrHugeCountsAreRefused) {
  EXPECT_THAT(refusal_after(dir("a"), [](Json& j) { j["next_generation"] = 2.5; }), HasSubstr("next_generation = 2.5"));
  EXPECT_THAT(refusal_after(dir("b"), [](Json& j) { j["seed"] = -7; }), HasSubstr("seed = -7"));
  EXPECT_THAT(refusal_after(dir("c"), [](Json& j) { j["simulations"] = 1e300; }), HasSubstr("simulations = 1e+300"));
  EXPECT_THAT(refusal_after(dir("d"), [](Json& j) { j["next_generation"] = 7; }),
              AllOf(HasSubstr("next_generation = 7"), HasSubstr("[0, 6]")));
}

TEST_F(Checkpoint, EmptyGaTomlIsRefusedNotReadAsTheDefaults) {
  EXPECT_THAT(refusal_after(dir("a"), [](Json& j) { j["ga_toml"] = ""; }), HasSubstr("ga_toml = \"\""));
  EXPECT_THAT(refusal_after(dir("b"), [](Json& j) { j["ga_toml"] = "[ga]\npopulation = 8\n"; }), HasSubstr("ga_toml"));
}

TEST_F(Checkpoint, EarlierGenerationThanTheFilesHoldIsRefusedInsteadOfAppendingRowsTwice) {
  const std::string d = dir("a");
  const std::string message = refusal_after(d, [](Json& j) { j["next_generation"] = 3; });
  EXPECT_THAT(message, AllOf(HasSubstr("generations.csv"), HasSubstr("refusing to cut")));
  EXPECT_EQ(std::ranges::count(file(d, "generations.csv"), '\n'), 1 + 6);
}

TEST_F(Checkpoint, RecordedLengthBelowTheFileIsRefusedAndNothingIsCut) {
  const std::string d = dir("a");
  run(spec_for(d));
  const std::string jsonl = file(d, "evaluations.jsonl");
  for (const std::uintmax_t bytes : {std::uintmax_t{0}, std::uintmax_t{jsonl.size() / 2}}) {
    Json j = load(d);
    j["evaluations_jsonl_bytes"] = bytes;
    store(d, j);
    EXPECT_THAT(refusal(resumed(spec_for(d))), AllOf(HasSubstr("evaluations.jsonl"), HasSubstr("refusing to cut")))
        << bytes;
    EXPECT_EQ(file(d, "evaluations.jsonl"), jsonl);
  }
}

TEST_F(Checkpoint, EditWithoutItsChecksumIsRefused) {
  const std::string d = dir("a");
  run(spec_for(d, 6));
  std::string text = file(d, "checkpoint.json");
  const std::size_t at = text.find("\"wall_seconds\": ");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 16, "1");  // a digit more: still valid JSON, still a valid field
  std::ofstream((fs::path(d) / "checkpoint.json").string(), std::ios::trunc) << text;
  EXPECT_THAT(refusal(resumed(spec_for(d, 8))), AllOf(HasSubstr("checksum"), HasSubstr("cut or edited")));
}

// A digit changed inside what a resume keeps (same length, still a valid row) is refused: the
// checkpoint's checksums cover the kept part of both files, and nothing is cut.
TEST_F(Checkpoint, AnEditedRowInsideTheKeptPartOfEitherFileIsRefused) {
  for (const char* name : {"generations.csv", "evaluations.jsonl"}) {
    const std::string d = dir(name);
    run(spec_for(d, 4));
    std::string text = file(d, name);
    const std::size_t at = text.find_first_of("123456789", text.find('\n') + 1);
    ASSERT_NE(at, std::string::npos);
    text[at] = text[at] == '9' ? '8' : static_cast<char>(text[at] + 1);
    std::ofstream((fs::path(d) / name).string(), std::ios::trunc) << text;
    EXPECT_THAT(refusal(resumed(spec_for(d, 6))),
                AllOf(HasSubstr(name), HasSubstr("do not match the checkpoint's checksum"), HasSubstr("edited")))
        << name;
    EXPECT_EQ(file(d, name), text) << "nothing is cut";
  }
}

// A checkpoint written before the checksums of the kept files existed resumes as it always did,
// and the next checkpoint records them.
TEST_F(Checkpoint, ACheckpointWithoutTheKeptFilesChecksumsResumesAndRecordsThem) {
  run(spec_for(dir("straight"), 6));
  const std::string d = dir("old");
  run(spec_for(d, 4));
  Json j = load(d);
  ASSERT_TRUE(j.contains("generations_csv_checksum") && j.contains("evaluations_jsonl_checksum"));
  j.erase("generations_csv_checksum");
  j.erase("evaluations_jsonl_checksum");
  store(d, j);
  EXPECT_TRUE(run(resumed(spec_for(d, 6))).finished);
  EXPECT_EQ(file(d, "evaluations.jsonl"), file(dir("straight"), "evaluations.jsonl"));
  const Json again = load(d);
  EXPECT_EQ(again["evaluations_jsonl_checksum"], load(dir("straight"))["evaluations_jsonl_checksum"]);
  EXPECT_EQ(again["generations_csv_checksum"].get<std::string>(),
            sim::checksum(file(d, "generations.csv").substr(0, again["generations_csv_bytes"].get<std::size_t>())));
}

// The checksum is the published FNV-1a 64 (test vectors of the reference: "" and "a"), and the
// hash carried on over appended bytes is the hash of the whole, which is what lets a checkpoint
// record a growing file's checksum without reading it again.
TEST(Fnv1a64, IsTheReferenceHashAndCarriesOnOverAppends) {
  EXPECT_EQ(sim::fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(sim::fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  const std::string a = "generation,best\n", b = "1,0.5\n2,0.75\n";
  EXPECT_EQ(sim::fnv1a64(b, sim::fnv1a64(a)), sim::fnv1a64(a + b));
  EXPECT_NE(sim::fnv1a64(a, sim::fnv1a64(b)), sim::fnv1a64(a + b));
}

TEST_F(Checkpoint, TruncatedOrNonJsonCheckpointNamesTheFile) {
  const std::string d = dir("a");
  run(spec_for(d));
  const std::string text = file(d, "checkpoint.json");
  std::ofstream((fs::path(d) / "checkpoint.json").string(), std::ios::trunc) << text.substr(0, text.size() / 2);
  EXPECT_THAT(refusal(resumed(spec_for(d))),
              AllOf(HasSubstr(d + "/checkpoint.json is damaged"), HasSubstr("not JSON")));
}

TEST_F(Checkpoint, OlderFormatWithoutChecksumStillResumesExactly) {
  run(spec_for(dir("straight"), 6));
  const std::string d = dir("old");
  int generations = 0;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) { ++generations; };
  hooks.stop_requested = [&] { return generations >= 3; };
  run(spec_for(d), hooks);
  Json j = load(d);
  j.erase("checksum");
  j["format"] = "swarmtune-evolve-checkpoint/1";
  std::ofstream((fs::path(d) / "checkpoint.json").string(), std::ios::trunc) << j.dump(1) << "\n";
  EXPECT_TRUE(run(resumed(spec_for(d))).finished);
  EXPECT_EQ(file(d, "evaluations.jsonl"), file(dir("straight"), "evaluations.jsonl"));
  EXPECT_EQ(file(d, "best.json"), file(dir("straight"), "best.json"));
}

TEST_F(Checkpoint, StoredProtocolIsComparedByValueNotByText) {
  // A checkpoint whose protocol text is another form of the same protocol (here the readable
  // numbers of config.toml instead of toml++'s 17 digits) resumes; a different value does not.
  const auto spec_with = [](const std::string& d, const fitness::Protocol& p) {
    RunSpec spec = spec_for(d, 4);
    spec.protocol_toml = fitness::protocol_to_toml(p);
    return spec;
  };
  const fitness::Protocol paper = fitness::paper_protocol();
  run(spec_with(dir("straight"), paper));
  const std::string d = dir("reworded");
  int generations = 0;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) { ++generations; };
  hooks.stop_requested = [&] { return generations >= 2; };
  run(spec_with(d, paper), hooks);
  Json j = load(d);
  const std::string exact = j["protocol_toml"];
  j["protocol_toml"] = fitness::readable_numbers(exact);
  ASSERT_NE(j["protocol_toml"], exact);
  store(d, j);
  EXPECT_TRUE(run(resumed(spec_with(d, paper))).finished);
  EXPECT_EQ(file(d, "evaluations.jsonl"), file(dir("straight"), "evaluations.jsonl"));
  EXPECT_EQ(file(d, "best.json"), file(dir("straight"), "best.json"));

  fitness::Protocol other = paper;
  other.variants[0].scenario.controller.decision_period = 31.0;
  EXPECT_THAT(refusal(resumed(spec_with(d, other))), HasSubstr("different protocol"));
}

TEST_F(Checkpoint, InterruptedExtensionKeepsThePreviousAnswer) {
  const std::string d = dir("a");
  run(spec_for(d, 4));
  const std::string answer = file(d, "best.json");
  int generations = 0;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) { ++generations; };
  hooks.stop_requested = [&] { return generations >= 1; };
  const RunOutcome extension = run(resumed(spec_for(d, 8)), hooks);
  EXPECT_FALSE(extension.finished);
  ASSERT_TRUE(fs::exists(fs::path(d) / "best.json"));
  EXPECT_EQ(file(d, "best.json"), answer);
}

TEST_F(Checkpoint, StopDuringTheHeldOutPhaseLeavesAResumableRunWithTheSameAnswer) {
  run(spec_for(dir("straight")));
  const std::string d = dir("stopped");
  int held_out_calls = 0;
  const Objective held = [&](std::span<const fitness::Candidate> c, std::uint64_t round) {
    ++held_out_calls;
    return testing::fake_objective(100, 2)(c, round);
  };
  RunHooks hooks;
  hooks.stop_requested = [&] { return held_out_calls >= 1; };
  const RunOutcome stopped = run_evolution(spec_for(d), testing::fake_objective(20, 1), held, hooks);
  EXPECT_FALSE(stopped.finished);
  EXPECT_EQ(held_out_calls, 1);  // stopped after the first finalist, not after all four
  EXPECT_FALSE(fs::exists(fs::path(d) / "best.json"));
  EXPECT_TRUE(run(resumed(spec_for(d))).finished);
  EXPECT_EQ(file(d, "evaluations.jsonl"), file(dir("straight"), "evaluations.jsonl"));
  EXPECT_EQ(file(d, "best.json"), file(dir("straight"), "best.json"));
}

// A long run is committed with evaluations.jsonl.gz only (the plain file ignored by git): a clone
// that resumes from it must continue the same run, byte for byte, and refuse a damaged or stale copy
// before it writes anything.
RunSpec gzipped(RunSpec spec) {
  spec.gzip_evaluations = true;
  return spec;
}

std::string inflated(const std::string& d) {
  const std::string gz = (fs::path(d) / "evaluations.jsonl.gz").string();
  return sim::gunzip(sim::read_file(gz), gz, std::size_t{1} << 30);
}

// Runs 6 generations stopped after 3, as Ctrl-C would, keeping the gzip copy.
void stopped_after_three(const std::string& d) {
  int generations = 0;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) { ++generations; };
  hooks.stop_requested = [&] { return generations >= 3; };
  ASSERT_FALSE(run(gzipped(spec_for(d)), hooks).finished);
}

TEST_F(Checkpoint, GzipCopyAloneResumesToTheUninterruptedRunsBytes) {
  const std::string straight = dir("straight");
  run(spec_for(straight));
  const std::string d = dir("clone");
  stopped_after_three(d);
  EXPECT_EQ(inflated(d), file(d, "evaluations.jsonl"));  // the copy is current at the stop
  fs::remove(fs::path(d) / "evaluations.jsonl");         // what a clean clone has
  // Resumed without the flag: the copy in the directory keeps it on.
  EXPECT_TRUE(run(resumed(spec_for(d))).finished);
  EXPECT_EQ(file(d, "evaluations.jsonl"), file(straight, "evaluations.jsonl"));
  EXPECT_EQ(file(d, "best.json"), file(straight, "best.json"));  // (generations.csv differs in wall_seconds)
  EXPECT_EQ(inflated(d), file(straight, "evaluations.jsonl"));
}

TEST_F(Checkpoint, OldPlainFileBesideANewerCopyIsReplacedFromTheCopy) {
  const std::string straight = dir("straight");
  run(spec_for(straight));
  const std::string d = dir("checkout");
  stopped_after_three(d);
  // An untracked plain file from an earlier checkout: one generation shorter than the checkpoint.
  const std::string full = file(d, "evaluations.jsonl");
  std::string shorter = full.substr(0, full.size() - 1);
  shorter = shorter.substr(0, shorter.rfind('\n') + 1);
  sim::write_file_atomic((fs::path(d) / "evaluations.jsonl").string(), shorter);
  EXPECT_TRUE(run(resumed(spec_for(d))).finished);
  EXPECT_EQ(file(d, "evaluations.jsonl"), file(straight, "evaluations.jsonl"));
}

TEST_F(Checkpoint, DamagedGzipCopyIsRefusedNamingItAndNothingIsWritten) {
  const std::string d = dir("damaged");
  stopped_after_three(d);
  fs::remove(fs::path(d) / "evaluations.jsonl");
  const fs::path gz = fs::path(d) / "evaluations.jsonl.gz";
  std::string bytes = sim::read_file(gz.string());
  const std::string checkpoint = file(d, "checkpoint.json");
  for (std::size_t i = bytes.size() / 3; i < bytes.size() / 3 + 16; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5a);
  sim::write_file_atomic(gz.string(), bytes);
  EXPECT_THAT(refusal(resumed(spec_for(d))), AllOf(HasSubstr(gz.string()), HasSubstr("damaged")));
  // Cut short, as an interrupted copy would be.
  sim::write_file_atomic(gz.string(), bytes.substr(0, 20));
  EXPECT_THAT(refusal(resumed(spec_for(d))), AllOf(HasSubstr(gz.string()), HasSubstr("cut short")));
  sim::write_file_atomic(gz.string(), "{\"phase\": \"train\"}\n");
  EXPECT_THAT(refusal(resumed(spec_for(d))), AllOf(HasSubstr(gz.string()), HasSubstr("not a gzip file")));
  EXPECT_FALSE(fs::exists(fs::path(d) / "evaluations.jsonl"));
  EXPECT_EQ(file(d, "checkpoint.json"), checkpoint);
}

TEST_F(Checkpoint, GzipCopyOlderThanTheCheckpointIsRefused) {
  const std::string d = dir("stale");
  int generations = 0;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) { ++generations; };
  hooks.stop_requested = [&] { return generations >= 2; };
  run(gzipped(spec_for(d)), hooks);
  const std::string old_copy = file(d, "evaluations.jsonl.gz");
  generations = 0;
  hooks.stop_requested = [&] { return generations >= 1; };
  run(resumed(spec_for(d)), hooks);
  fs::remove(fs::path(d) / "evaluations.jsonl");
  sim::write_file_atomic((fs::path(d) / "evaluations.jsonl.gz").string(), old_copy);
  EXPECT_THAT(refusal(resumed(spec_for(d))),
              AllOf(HasSubstr("evaluations.jsonl.gz"), HasSubstr("older than the checkpoint")));
}

}  // namespace
}  // namespace swarmtune::ga
