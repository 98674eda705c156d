// `swarmtune landscape --shard I/N` and `--merge` (experiments/commands/landscape_shard.h): the
// shards of a grid, merged, are byte for byte the landscape one process writes, computed in the
// same test; an incomplete or foreign set of shards is refused naming what is wrong. Also the
// landscape's picture (experiments/plot_landscape.py) with GA answers marked from best.json.

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using ::testing::HasSubstr;

class LandscapeShards : public swarmtune::test::TempDirTest {
 protected:
  LandscapeShards() : TempDirTest("swarmtune_shards_") {}
  std::string path(const std::string& name) const {
    std::string quoted = "'";
    quoted += (dir_ / name).string();
    return quoted += "'";
  }
  // A small grid on the ODE engine (fast, deterministic).
  const std::string grid_ = "landscape --engine model --theta 0:1:3 --log-rho 0:6:5 --trials 2 --seed 4 ";
};

TEST_F(LandscapeShards, MergedShardsAreTheUnshardedFile) {
  ASSERT_EQ(run(grid_ + "--batch 4 --out " + path("whole.csv")).status, 0);
  for (const char* shard : {"0/4", "1/4", "2/4", "3/4"}) {
    const std::string name = std::string("part") + shard[0] + ".csv";
    const Result r = run(grid_ + "--batch 2 --shard " + shard + " --out " + path(name));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  // Shard 0 of 4 holds points 0, 4, 8, 12 of the 15: four rows under the header.
  EXPECT_EQ(swarmtune::test::lines(slurp(dir_ / "part0.csv")).size(), 5u);
  const Result merged = run(grid_ + "--merge " + path("part2.csv") + " " + path("part0.csv") + " " + path("part3.csv") +
                            " " + path("part1.csv") + " --out " + path("merged.csv"));
  ASSERT_EQ(merged.status, 0) << merged.output;
  EXPECT_EQ(slurp(dir_ / "merged.csv"), slurp(dir_ / "whole.csv"));
  EXPECT_EQ(swarmtune::test::lines(slurp(dir_ / "merged.csv")).size(), 16u);
}

TEST_F(LandscapeShards, AnIncompleteOrForeignSetIsRefused) {
  ASSERT_EQ(run(grid_ + "--shard 0/2 --out " + path("a.csv")).status, 0);
  const Result half = run(grid_ + "--merge " + path("a.csv") + " --out " + path("m.csv"));
  EXPECT_EQ(half.status, 2);
  EXPECT_THAT(half.output, HasSubstr("--merge: 7 of 15 grid points are in none of the 1 files, first (i = 0, j = 1)"));
  EXPECT_FALSE(fs::exists(dir_ / "m.csv"));
  const Result other_seed =
      run("landscape --engine model --theta 0:1:3 --log-rho 0:6:5 --trials 2 "
          "--seed 5 --merge " +
          path("a.csv") + " --out " + path("m.csv"));
  EXPECT_EQ(other_seed.status, 2);
  EXPECT_THAT(other_seed.output, HasSubstr("was made with another protocol, seed, engine or grid"));
  const Result bad = run(grid_ + "--shard 2/2 --out " + path("b.csv"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("--shard = \"2/2\": I must be in [0, N)"));
}

TEST_F(LandscapeShards, ShardsNeedCommonRandomNumbers) {
  std::string protocol = slurp(fs::path(SWARMTUNE_SOURCE_DIR) / "experiments/protocols/paper.toml");
  const std::string on = "common_random_numbers = true";
  ASSERT_NE(protocol.find(on), std::string::npos);
  protocol.replace(protocol.find(on), on.size(), "common_random_numbers = false");
  { std::ofstream(dir_ / "own_trials.toml") << protocol; }
  const Result r = run("landscape " + path("own_trials.toml") +
                       " --engine model --theta 0:1:2 "
                       "--log-rho 0:6:2 --trials 1 --shard 0/2 --out " +
                       path("a.csv"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--shard = \"0/2\": needs a protocol with common_random_numbers = true"));
  EXPECT_FALSE(fs::exists(dir_ / "a.csv"));
}

using swarmtune::test::shell;

TEST_F(LandscapeShards, ThePlotMarksGaAnswersAndNamesABadBestJson) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no matplotlib";
  ASSERT_EQ(run(grid_ + "--out " + path("l.csv")).status, 0);
  fs::create_directory(dir_ / "seed7");
  { std::ofstream(dir_ / "seed7/best.json") << R"({"theta": 0.4, "rho": 3.0e4, "fitness": 0.25})"; }
  { std::ofstream(dir_ / "broken.json") << R"({"theta": 0.4})"; }
  const std::string script = "/usr/bin/python3 '" + std::string(SWARMTUNE_SOURCE_DIR) +
                             "/experiments/plot_landscape.py' " + path("l.csv") + " --out " + path("l.png");
  const Result good = shell(script + " --mark " + path("seed7/best.json"));
  ASSERT_EQ(good.status, 0) << good.output;
  EXPECT_GT(fs::file_size(dir_ / "l.png"), 1000u);
  fs::remove(dir_ / "l.png");
  const Result bad = shell(script + " --mark " + path("broken.json"));
  EXPECT_NE(bad.status, 0);
  EXPECT_THAT(bad.output, HasSubstr((dir_ / "broken.json").string() + ": not a best.json with theta, rho and fitness"));
  EXPECT_FALSE(fs::exists(dir_ / "l.png")) << "no picture from a bad --mark";
}

}  // namespace
