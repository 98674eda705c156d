// End to end (SWARMTUNE_BINARY): --minimize. The program tests/support/bowl_objective.sh is a
// convex bowl over x, y whose lowest value, 2, is at (1.5, -0.5), with no noise; evolve, refine
// (LN_SBPLX) and compare minimise it and find that minimum within a stated tolerance, and every
// file shows the program's own values (at least 2, never their negation) and says the direction.
// A resume in the other direction, both flags together and --minimize on the paper's problem are
// refused in one line.

#include <cmath>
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
using swarmtune::test::csv_cells;
using swarmtune::test::lines;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using ::testing::HasSubstr;
using ::testing::Not;

const std::string kSource = SWARMTUNE_SOURCE_DIR;
const std::string kProgram = "--objective-command '" + kSource + "/tests/support/bowl_objective.sh' --space '" +
                             kSource + "/tests/support/bowl_space.toml' ";
constexpr double kMinimum = 2.0;  // the bowl's lowest value, at x = 1.5, y = -0.5

std::size_t column(const std::string& header, const std::string& name) {
  const std::vector<std::string> names = csv_cells(header);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return i;
  ADD_FAILURE() << "no column " << name << " in " << header;
  return 0;
}

class DirectionCli : public swarmtune::test::TempDirTest {
 protected:
  DirectionCli() : TempDirTest("swarmtune_direction_cli_") {}
  void SetUp() override {
    if (!swarmtune::test::have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
};

TEST_F(DirectionCli, EvolveMinimisesAConvexProgramAndItsFilesShowTheProgramsValues) {
  const std::string out = dir("run");
  const Result r = run("evolve " + kProgram +
                       "--minimize --population 16 --generations 15 --reevaluate-top 3 --hall-of-fame 2 "
                       "--held-out-trials 1 --threads 2 --quiet --out '" +
                       out + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json best = nlohmann::json::parse(slurp(fs::path(out) / "best.json"));
  EXPECT_EQ(best["direction"], "minimize");
  // The held-out value is the program's own (>= 2), and the GA got within 0.2 of the minimum.
  EXPECT_GE(best["fitness"].get<double>(), kMinimum) << best.dump();
  EXPECT_LE(best["fitness"].get<double>(), kMinimum + 0.2) << best.dump();
  EXPECT_NEAR(best["x"].get<double>(), 1.5, 0.5);
  EXPECT_NEAR(best["y"].get<double>(), -0.5, 0.5);
  EXPECT_GE(best["training_fitness"].get<double>(), kMinimum);
  EXPECT_THAT(slurp(fs::path(out) / "config.toml"), HasSubstr("direction = \"minimize\""));
  // generations.csv: the best of each generation is its lowest value, which elitism on a
  // noise-free objective never lets rise; the mean is at least the best.
  const std::vector<std::string> rows = lines(slurp(fs::path(out) / "generations.csv"));
  ASSERT_EQ(rows.size(), 16u);
  const std::size_t b = column(rows[0], "best_fitness"), m = column(rows[0], "mean_fitness");
  double previous = INFINITY;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double best_fitness = std::stod(csv_cells(rows[i])[b]), mean = std::stod(csv_cells(rows[i])[m]);
    EXPECT_GE(best_fitness, kMinimum) << rows[i];
    EXPECT_LE(best_fitness, previous) << rows[i];
    EXPECT_GE(mean, best_fitness) << rows[i];
    previous = best_fitness;
  }
  // Every logged evaluation is the program's value: the x, y it was given put back into the bowl.
  for (const std::string& line : lines(slurp(fs::path(out) / "evaluations.jsonl"))) {
    const nlohmann::json e = nlohmann::json::parse(line);
    const double x = e["x"].get<double>(), y = e["y"].get<double>();
    EXPECT_NEAR(e["fitness"].get<double>(), (x - 1.5) * (x - 1.5) + (y + 0.5) * (y + 0.5) + 2.0, 1e-9) << line;
    if (e["phase"] == "held_out") EXPECT_GE(e["training_fitness"].get<double>(), kMinimum) << line;
  }
  // The last generation's row is the best so far, which the answer line repeats.
  EXPECT_THAT(r.output, HasSubstr("best: x = "));
}

TEST_F(DirectionCli, RefineWithSimplexMinimisesAConvexProgram) {
  const std::string out = dir("refine");
  const Result r = run("refine " + kProgram +
                       "--minimize --start x=-3,y=2 --algorithm LN_SBPLX --budget 200 --held-out-trials 1 --quiet "
                       "--out '" +
                       out + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json best = nlohmann::json::parse(slurp(fs::path(out) / "best.json"));
  EXPECT_EQ(best["direction"], "minimize");
  EXPECT_EQ(best["objective"]["direction"], "minimize");
  // A simplex on a smooth bowl: within 1e-3 of the minimum and 0.05 of its place.
  EXPECT_GE(best["training_fitness"].get<double>(), kMinimum);
  EXPECT_LE(best["training_fitness"].get<double>(), kMinimum + 1e-3) << best.dump();
  EXPECT_NEAR(best["x"].get<double>(), 1.5, 0.05);
  EXPECT_NEAR(best["y"].get<double>(), -0.5, 0.05);
  EXPECT_NEAR(best["fitness"].get<double>(), best["training_fitness"].get<double>(), 1e-12);  // no noise
  const std::vector<std::string> rows = lines(slurp(fs::path(out) / "evaluations.csv"));
  ASSERT_GT(rows.size(), 10u);
  const std::size_t f = column(rows[0], "fitness");
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_GE(std::stod(csv_cells(rows[i])[f]), kMinimum) << rows[i];
  EXPECT_THAT(r.output, HasSubstr("training fitness 2.0000"));

  // The same run resumed without --minimize would maximise: refused, naming the direction.
  const Result other = run("refine " + kProgram +
                           "--start x=-3,y=2 --algorithm LN_SBPLX --budget 200 --held-out-trials 1 --quiet "
                           "--resume --out '" +
                           out + "'");
  EXPECT_EQ(other.status, 2) << other.output;
  EXPECT_THAT(other.output, HasSubstr("objective.direction: \"minimize\" in the run, absent now (maximize)"));
  EXPECT_EQ(lines(other.output).size(), 1u) << other.output;
  // In its own direction the journal replays it to the same evaluations.
  const std::string log = slurp(fs::path(out) / "evaluations.csv");
  const Result same = run("refine " + kProgram +
                          "--minimize --start x=-3,y=2 --algorithm LN_SBPLX --budget 200 --held-out-trials 1 --quiet "
                          "--resume --out '" +
                          out + "'");
  EXPECT_EQ(same.status, 0) << same.output;
  EXPECT_EQ(slurp(fs::path(out) / "evaluations.csv"), log);
}

TEST_F(DirectionCli, CompareMinimisesAConvexProgramAndItsTablesShowTheProgramsValues) {
  const std::string out = dir("cmp");
  const Result r = run("compare " + kProgram +
                       "--minimize --optimisers ga,LN_SBPLX --budget 150 --repeats 2 --held-out-trials 1 "
                       "--checkpoints 2 --ga-population 10 --threads 2 --out '" +
                       out + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("minimised (lower is better)"));
  const nlohmann::json summary = nlohmann::json::parse(slurp(fs::path(out) / "compare.json"));
  EXPECT_EQ(summary["direction"], "minimize");
  // Each optimiser's median final answer: the program's value, within 0.5 of the minimum (the GA's
  // 150 runs) and 1e-2 (the simplex's).
  for (const nlohmann::json& row : summary["table"]) {
    EXPECT_GE(row["median"].get<double>(), kMinimum) << row.dump();
    EXPECT_LE(row["median"].get<double>(), kMinimum + (row["optimiser"] == "ga" ? 0.5 : 1e-2)) << row.dump();
  }
  const std::vector<std::string> runs = lines(slurp(fs::path(out) / "runs.csv"));
  const std::size_t t = column(runs[0], "training_fitness"), h = column(runs[0], "held_out_fitness");
  for (std::size_t i = 1; i < runs.size(); ++i) {
    EXPECT_GE(std::stod(csv_cells(runs[i])[t]), kMinimum) << runs[i];
    EXPECT_GE(std::stod(csv_cells(runs[i])[h]), kMinimum) << runs[i];
  }
  const std::vector<std::string> log = lines(slurp(fs::path(out) / "evaluations.csv"));
  const std::size_t f = column(log[0], "fitness");
  for (std::size_t i = 1; i < log.size(); ++i) EXPECT_GE(std::stod(csv_cells(log[i])[f]), kMinimum) << log[i];
  // Resumed without --minimize it would maximise: refused before any run.
  const Result other = run("compare " + kProgram +
                           "--optimisers ga,LN_SBPLX --budget 150 --repeats 2 --held-out-trials 1 --checkpoints 2 "
                           "--ga-population 10 --threads 2 --resume --out '" +
                           out + "'");
  EXPECT_EQ(other.status, 2) << other.output;
  EXPECT_THAT(other.output, HasSubstr("objective.direction: \"minimize\" in the run, absent now (maximize)"));
}

TEST_F(DirectionCli, AResumeInTheOtherDirectionIsRefusedInOneLine) {
  const std::string out = dir("run");
  const std::string flags = "--population 8 --reevaluate-top 2 --hall-of-fame 1 --held-out-trials 1 --quiet ";
  ASSERT_EQ(run("evolve " + kProgram + flags + "--minimize --generations 2 --out '" + out + "'").status, 0);
  for (const std::string& again :
       {"evolve " + kProgram + flags + "--maximize --generations 3 --resume --out '" + out + "'",
        "evolve --maximize --generations 3 --quiet --resume --out '" + out + "'"}) {
    const Result r = run(again);
    EXPECT_NE(r.status, 0) << again;
    EXPECT_THAT(r.output, HasSubstr("was run to minimize the objective, not to maximize")) << r.output;
    EXPECT_EQ(lines(r.output).size(), 1u) << r.output;
  }
  // Its own direction: from the checkpoint with no flag, or with --minimize again.
  const Result same = run("evolve --generations 3 --resume --out '" + out + "'");
  EXPECT_EQ(same.status, 0) << same.output;
  EXPECT_EQ(nlohmann::json::parse(slurp(fs::path(out) / "best.json"))["direction"], "minimize");
}

TEST_F(DirectionCli, BothFlagsOrMinimizeOnThePapersProblemAreRefused) {
  const Result both = run("evolve " + kProgram + "--minimize --maximize --generations 2 --out '" + dir("a") + "'");
  EXPECT_EQ(both.status, 2);
  EXPECT_THAT(both.output, HasSubstr("--minimize and --maximize: give one of them"));
  const Result refine_both =
      run("refine " + kProgram + "--minimize --maximize --algorithm LN_SBPLX --budget 10 --out '" + dir("b") + "'");
  EXPECT_EQ(refine_both.status, 2);
  EXPECT_THAT(refine_both.output, HasSubstr("--minimize and --maximize: give one of them"));
  const Result paper = run("evolve --minimize --generations 2 --out '" + dir("c") + "'");
  EXPECT_EQ(paper.status, 2);
  EXPECT_THAT(paper.output, HasSubstr("--minimize needs --objective-command: the paper's fitness is maximised"));
  EXPECT_FALSE(fs::exists(dir_ / "a" / "checkpoint.json"));
}

TEST_F(DirectionCli, ASpaceFilesDirectionIsReadAndAFlagOverridesIt) {
  {
    std::ofstream space(dir("space.toml"));
    space << "[ga]\ndirection = \"minimize\"\n\n" << slurp(kSource + "/tests/support/bowl_space.toml");
  }
  const std::string program =
      "--objective-command '" + kSource + "/tests/support/bowl_objective.sh' --space '" + dir("space.toml") + "' ";
  const std::string flags = "--population 8 --generations 2 --reevaluate-top 2 --hall-of-fame 1 --quiet ";
  ASSERT_EQ(run("evolve " + program + flags + "--out '" + dir("file") + "'").status, 0);
  EXPECT_EQ(nlohmann::json::parse(slurp(dir_ / "file" / "best.json"))["direction"], "minimize");
  ASSERT_EQ(run("evolve " + program + flags + "--maximize --out '" + dir("flag") + "'").status, 0);
  EXPECT_FALSE(nlohmann::json::parse(slurp(dir_ / "flag" / "best.json")).contains("direction"));
  EXPECT_THAT(slurp(dir_ / "flag" / "config.toml"), Not(HasSubstr("direction")));
  // A word other than the two is refused naming the file and the field.
  {
    std::ofstream space(dir("bad.toml"));
    space << "[ga]\ndirection = \"lowest\"\n\n" << slurp(kSource + "/tests/support/bowl_space.toml");
  }
  const Result bad = run("evolve --objective-command '" + kSource + "/tests/support/bowl_objective.sh' --space '" +
                         dir("bad.toml") + "' " + flags + "--out '" + dir("bad") + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("bad.toml: ga.direction = \"lowest\": allowed: \"maximize\""));
}

}  // namespace
