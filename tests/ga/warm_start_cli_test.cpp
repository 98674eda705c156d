// End to end (SWARMTUNE_BINARY): evolve --from FILE, a warm start. Generation 0 holds the file's
// points in its first places (evaluations.jsonl shows them), the rest as a run without them draws;
// the run's config.toml records them ([[ga.initial]]), so the file the run writes repeats it and a
// resume keeps them; the same seed and file give the same bytes. A file whose point does not fit
// the space is refused in one line naming the file, the field, the value and what is allowed.

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::lines;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using swarmtune::test::without_wall;
using ::testing::HasSubstr;

const std::string kSource = SWARMTUNE_SOURCE_DIR;
// x, y real, n integer in [0, 6], kind one of a, b, c (tests/support/mixed_space.toml).
const std::string kMixed = "--objective-command '" + kSource + "/tests/support/mixed_objective.py' --space '" +
                           kSource + "/tests/support/mixed_space.toml' ";
const std::string kSmall =
    "--population 8 --generations 2 --reevaluate-top 2 --hall-of-fame 1 --held-out-trials 1 "
    "--threads 2 --quiet ";

// The training evaluations of generation 0, by index.
std::vector<nlohmann::json> generation_zero(const fs::path& run_dir) {
  std::vector<nlohmann::json> out;
  for (const std::string& line : lines(slurp(run_dir / "evaluations.jsonl"))) {
    const nlohmann::json e = nlohmann::json::parse(line);
    if (e["phase"] == "train" && e["generation"] == 0) out.push_back(e);
  }
  return out;
}

class WarmStartCli : public swarmtune::test::TempDirTest {
 protected:
  WarmStartCli() : TempDirTest("swarmtune_warm_start_cli_") {}
  void SetUp() override {
    if (!swarmtune::test::have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir(name)) << text;
    return dir(name);
  }
};

TEST_F(WarmStartCli, APopulationFilesPointsAreTheFirstOfGenerationZeroAndTheRestAsWithoutThem) {
  // Columns in any order; a categorical by its choice.
  const std::string file = write("population.csv", "kind,x,y,n\nb,2,-1,3\n\nc,-4.5,2.5,0\n");
  const Result r = run("evolve " + kMixed + kSmall + "--seed 5 --from '" + file + "' --out '" + dir("warm") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<nlohmann::json> warm = generation_zero(dir_ / "warm");
  ASSERT_EQ(warm.size(), 8u);
  EXPECT_EQ(warm[0]["x"], 2.0);
  EXPECT_EQ(warm[0]["y"], -1.0);
  EXPECT_EQ(warm[0]["n"], 3.0);
  EXPECT_EQ(warm[0]["kind"], "b");
  EXPECT_EQ(warm[1]["x"], -4.5);
  EXPECT_EQ(warm[1]["y"], 2.5);
  EXPECT_EQ(warm[1]["n"], 0.0);
  EXPECT_EQ(warm[1]["kind"], "c");
  // The other six are what the same seed draws without --from.
  ASSERT_EQ(run("evolve " + kMixed + kSmall + "--seed 5 --out '" + dir("cold") + "'").status, 0);
  const std::vector<nlohmann::json> cold = generation_zero(dir_ / "cold");
  ASSERT_EQ(cold.size(), 8u);
  EXPECT_NE(cold[0]["x"], 2.0);
  for (std::size_t i = 2; i < 8; ++i)
    for (const char* key : {"x", "y", "n", "kind"}) EXPECT_EQ(warm[i][key], cold[i][key]) << i << " " << key;
  // Recorded in the run's configuration, by name.
  const std::string config = slurp(dir_ / "warm" / "config.toml");
  EXPECT_THAT(config, HasSubstr("[[ga.initial]]"));
  EXPECT_THAT(config, HasSubstr("kind = \"c\""));

  // The same seed and file: the same bytes.
  ASSERT_EQ(run("evolve " + kMixed + kSmall + "--seed 5 --from '" + file + "' --out '" + dir("again") + "'").status, 0);
  EXPECT_EQ(slurp(dir_ / "again" / "evaluations.jsonl"), slurp(dir_ / "warm" / "evaluations.jsonl"));
  EXPECT_EQ(without_wall(slurp(dir_ / "again" / "generations.csv")),
            without_wall(slurp(dir_ / "warm" / "generations.csv")));
  // And the config.toml the run wrote repeats it, points included.
  ASSERT_EQ(run("evolve '" + dir("warm/config.toml") + "' --quiet --out '" + dir("repeat") + "'").status, 0);
  EXPECT_EQ(slurp(dir_ / "repeat" / "evaluations.jsonl"), slurp(dir_ / "warm" / "evaluations.jsonl"));
}

TEST_F(WarmStartCli, ABestJsonOfEvolveOrRefineIsOnePoint) {
  ASSERT_EQ(run("evolve " + kMixed + kSmall + "--out '" + dir("first") + "'").status, 0);
  const nlohmann::json best = nlohmann::json::parse(slurp(dir_ / "first" / "best.json"));
  const Result r = run("evolve " + kMixed + kSmall + "--seed 9 --from '" + dir("first/best.json") + "' --out '" +
                       dir("second") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<nlohmann::json> second = generation_zero(dir_ / "second");
  for (const char* key : {"x", "y", "n", "kind"}) EXPECT_EQ(second.at(0)[key], best[key]) << key;

  ASSERT_EQ(run("refine " + kMixed +
                "--start x=1.25,y=0.5,n=4,kind=c --algorithm LN_SBPLX --budget 3 --held-out-trials 0 --quiet --out '" +
                dir("refine") + "'")
                .status,
            0);
  const nlohmann::json refined = nlohmann::json::parse(slurp(dir_ / "refine" / "best.json"));
  ASSERT_EQ(
      run("evolve " + kMixed + kSmall + "--from '" + dir("refine/best.json") + "' --out '" + dir("third") + "'").status,
      0);
  for (const char* key : {"x", "y", "n", "kind"}) EXPECT_EQ(generation_zero(dir_ / "third").at(0)[key], refined[key]);
}

TEST_F(WarmStartCli, AResumeKeepsThePointsAndOtherPointsAreRefused) {
  const std::string file = write("population.csv", "x,y,n,kind\n2,-1,3,b\n");
  const std::string flags =
      "--population 8 --reevaluate-top 2 --hall-of-fame 1 --held-out-trials 1 --threads 2 --quiet ";
  ASSERT_EQ(run("evolve " + kMixed + flags + "--generations 2 --from '" + file + "' --out '" + dir("run") + "'").status,
            0);
  // Extended from its checkpoint alone, or with the --space flags again: its points stand.
  const Result more = run("evolve --generations 3 --quiet --resume --out '" + dir("run") + "'");
  EXPECT_EQ(more.status, 0) << more.output;
  const Result again = run("evolve " + kMixed + flags + "--generations 4 --resume --out '" + dir("run") + "'");
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(generation_zero(dir_ / "run").at(0)["kind"], "b");
  const std::string other = write("other.csv", "x,y,n,kind\n1,1,1,a\n");
  const Result refused =
      run("evolve " + kMixed + flags + "--generations 5 --from '" + other + "' --resume --out '" + dir("run") + "'");
  EXPECT_NE(refused.status, 0);
  EXPECT_THAT(refused.output, HasSubstr("was started from 1 point(s) of its own"));
  EXPECT_EQ(lines(refused.output).size(), 1u) << refused.output;
}

TEST_F(WarmStartCli, AFileThatDoesNotFitTheSpaceIsRefusedNamingTheFieldAndValue) {
  struct Case {
    std::string name, text, message;
  };
  const std::vector<Case> cases = {
      {"unknown.csv", "x,y,n,kind,z\n1,1,1,a,0\n",
       "unknown.csv: line 2: z = 0: no parameter 'z' in the space (names: x, y, n, kind)"},
      {"missing.csv", "x,y,n\n1,1,1\n", "missing.csv: line 2: no value for kind (a point gives every parameter"},
      {"range.csv", "x,y,n,kind\n1,7,1,a\n", "range.csv: line 2: y = 7: must be a number in its range [-3, 3]"},
      {"fraction.csv", "x,y,n,kind\n1,1,2.5,a\n",
       "fraction.csv: line 2: n = 2.5: must be a whole number in its range [0, 6]"},
      {"text.csv", "x,y,n,kind\none,1,1,a\n", "text.csv: line 2: x = one: must be a number in its range [-5, 5]"},
      {"choice.csv", "x,y,n,kind\n1,1,1,a\n1,1,1,d\n",
       "choice.csv: line 3: kind = d: must be one of its choices (a, b, c)"},
      {"cells.csv", "x,y,n,kind\n1,1,1\n", "cells.csv: line 2: 3 values for the header's 4 names (x,y,n,kind)"},
      {"twice.csv", "x,y,n,kind,x\n1,1,1,a,2\n", "twice.csv: line 2: x is given twice"},
      {"empty.csv", "x,y,n,kind\n", "empty.csv: no point after its header"},
      {"best.json", "{\"x\": 1, \"y\": 1, \"n\": 1}", "best.json: no kind in it"},
      {"far.json", "{\"x\": 1, \"y\": 10, \"n\": 1, \"kind\": \"a\"}",
       "far.json: y = 10: must be a number in its range [-3, 3]"},
      {"many.csv",
       "x,y,n,kind\n" +
           [] {
             std::string rows;
             for (int i = 0; i < 9; ++i) rows += "1,1,1,a\n";
             return rows;
           }(),
       "many.csv: 9 points, more than the population (8) holds"},
  };
  for (const Case& c : cases) {
    const std::string file = write(c.name, c.text);
    const Result r = run("evolve " + kMixed + kSmall + "--from '" + file + "' --out '" + dir("run-" + c.name) + "'");
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.name;
    EXPECT_EQ(lines(r.output).size(), 1u) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / ("run-" + c.name) / "checkpoint.json")) << c.name;
  }
  const Result absent =
      run("evolve " + kMixed + kSmall + "--from '" + dir("nothing.csv") + "' --out '" + dir("x") + "'");
  EXPECT_EQ(absent.status, 2) << absent.output;
  EXPECT_THAT(absent.output, HasSubstr("nothing.csv"));
}

}  // namespace
