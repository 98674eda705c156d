// Golden outputs: tiny evolve, refine, landscape and compare runs on tests/fixtures/golden/
// protocol.toml with fixed seeds, compared byte for byte with the files that main's binary wrote
// before the N-dimensional parameter space (tests/fixtures/golden/generate.sh, from d1a0825, on 2 threads; these run on 1
// where the command allows). Timing fields (wall_seconds, wall_s and the like, and the checksums
// that cover them) are the only ones left out. config.toml is the one file whose text was
// meant to change: its protocol's numbers are now written shortest round-trip, so it must equal
// the old file with exactly that done to it. The run stopped after 2 of 3 generations, written
// by the old binary, must resume to the straight run's bytes.

#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fitness/protocol.h"
#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using Json = nlohmann::ordered_json;

const fs::path kGolden = fs::path(SWARMTUNE_SOURCE_DIR) / "tests" / "fixtures" / "golden";
const std::string kProtocol = "'" + (kGolden / "protocol.toml").string() + "' ";

// Every line without its last comma-separated field (generations.csv's wall_seconds).
std::string without_last_column(const std::string& csv) {
  std::string out;
  for (const std::string& line : swarmtune::test::lines(csv)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

// The JSON with the named top-level keys removed.
Json without(const std::string& text, std::initializer_list<const char*> keys) {
  Json j = Json::parse(text);
  for (const char* key : keys) j.erase(key);
  return j;
}

class Golden : public swarmtune::test::TempDirTest {
 protected:
  Golden() : TempDirTest("swarmtune_golden_") {}
  std::string out(const std::string& name) const { return "'" + (dir_ / name).string() + "'"; }
  void expect_evolve_files(const fs::path& got, const fs::path& want) const {
    EXPECT_EQ(slurp(got / "evaluations.jsonl"), slurp(want / "evaluations.jsonl"));
    EXPECT_EQ(slurp(got / "best.json"), slurp(want / "best.json"));
    EXPECT_EQ(without_last_column(slurp(got / "generations.csv")),
              without_last_column(slurp(want / "generations.csv")));
    // The checksums of the kept files came after the fixtures; they hash files compared above.
    const auto derived = {"wall_seconds", "checksum", "generations_csv_checksum", "evaluations_jsonl_checksum"};
    EXPECT_EQ(without(slurp(got / "checkpoint.json"), derived), without(slurp(want / "checkpoint.json"), derived));
    EXPECT_EQ(slurp(got / "config.toml"), swarmtune::fitness::readable_numbers(slurp(want / "config.toml")));
  }
};

TEST_F(Golden, EvolveWritesTheSameFilesAsBeforeOnOneThread) {
  const Result r = run("evolve " + kProtocol +
                       "--generations 3 --population 8 --held-out-trials 2 --seed 5 "
                       "--threads 1 --quiet --out " +
                       out("evolve"));
  ASSERT_EQ(r.status, 0) << r.output;
  expect_evolve_files(dir_ / "evolve", kGolden / "evolve");
  // The readable config.toml really is shorter where toml++ wrote 17 digits.
  const std::string config = slurp(dir_ / "evolve" / "config.toml");
  EXPECT_NE(config.find("control_step = 0.1\n"), std::string::npos) << config;
  EXPECT_EQ(config.find("0.10000000000000001"), std::string::npos) << config;
}

TEST_F(Golden, ARunWrittenByTheOldBinaryResumesToTheStraightRunsBytes) {
  fs::copy(kGolden / "evolve-2of3", dir_ / "resumed", fs::copy_options::recursive);
  ASSERT_NE(slurp(dir_ / "resumed" / "config.toml").find("0.10000000000000001"), std::string::npos)
      << "the fixture should be in the old text form";
  const Result r = run("evolve --generations 3 --threads 2 --quiet --resume --out " + out("resumed"));
  ASSERT_EQ(r.status, 0) << r.output;
  expect_evolve_files(dir_ / "resumed", kGolden / "evolve");
}

TEST_F(Golden, RefineWritesTheSameFilesAsBefore) {
  const Result r = run("refine " + kProtocol +
                       "--theta 0.8 --rho 300 --algorithm LN_SBPLX --budget 40 "
                       "--held-out-trials 2 --seed 5 --threads 2 --out " +
                       out("refine"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "refine" / "evaluations.csv"), slurp(kGolden / "refine" / "evaluations.csv"));
  EXPECT_EQ(slurp(dir_ / "refine" / "protocol.toml"), slurp(kGolden / "refine" / "protocol.toml"));
  EXPECT_EQ(without(slurp(dir_ / "refine" / "best.json"), {"wall_s"}),
            without(slurp(kGolden / "refine" / "best.json"), {"wall_s"}));
}

TEST_F(Golden, LandscapeWritesTheSameFilesAsBefore) {
  fs::create_directories(dir_ / "landscape");
  const Result r = run("landscape " + kProtocol +
                       "--theta 0:1:3 --log-rho 0:9:4 --trials 2 --seed 5 --threads 1 "
                       "--out " +
                       out("landscape/landscape.csv"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "landscape" / "landscape.csv"), slurp(kGolden / "landscape" / "landscape.csv"));
  // Its checksum covers wall_s, so it goes too.
  EXPECT_EQ(without(slurp(dir_ / "landscape" / "landscape.csv.meta.json"), {"wall_s", "checksum"}),
            without(slurp(kGolden / "landscape" / "landscape.csv.meta.json"), {"wall_s", "checksum"}));
}

TEST_F(Golden, CompareWritesTheSameFilesAsBefore) {
  const Result r = run("compare " + kProtocol +
                       "--optimisers ga,LN_SBPLX,GN_CRS2_LM --ga-population 4 "
                       "--budget 48 --repeats 2 --held-out-trials 2 --seed 5 --threads 1 --out " +
                       out("compare"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv", "table.txt"})
    EXPECT_EQ(slurp(dir_ / "compare" / f), slurp(kGolden / "compare" / f)) << f;
  // Run on 1 thread against fixtures made on 2: compare.json records the thread count.
  EXPECT_EQ(
      without(slurp(dir_ / "compare" / "compare.json"), {"held_out_wall_s", "training_wall_s", "wall_s", "threads"}),
      without(slurp(kGolden / "compare" / "compare.json"),
              {"held_out_wall_s", "training_wall_s", "wall_s", "threads"}));
}

}  // namespace
