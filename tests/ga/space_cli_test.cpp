// End to end (SWARMTUNE_BINARY, robot engine, tests/support/small_protocol.toml): a protocol
// with a [[parameters]] table declaring a third parameter (mean_run_duration) runs evolve, refine,
// compare and landscape, and every file they write carries the extra parameter; a bad table is one
// line naming the file and the field, exit 2.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/ga/space_fixture.h"
#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::lines;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using swarmtune::test::without_wall;
using ::testing::HasSubstr;

const char* const kParameters = swarmtune::test::kMeanRunDurationParameter;

class SpaceCli : public swarmtune::test::TempDirTest {
 protected:
  SpaceCli() : TempDirTest("swarmtune_space_cli_") {}
  void SetUp() override {
    if (!swarmtune::test::have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
  // The small protocol plus `extra` (a [[parameters]] table), written to dir_/name.
  std::string protocol(const std::string& name, const std::string& extra) {
    const std::string path = dir(name);
    std::ofstream(path) << slurp(std::string(SWARMTUNE_SOURCE_DIR) + "/tests/support/small_protocol.toml") << extra;
    return "'" + path + "'";
  }
};

TEST_F(SpaceCli, EvolveOnAThreeParameterSpaceWritesTheExtraColumnAndItsConfigRepeatsTheRun) {
  const std::string p = protocol("three.toml", kParameters);
  const Result r = run("evolve " + p +
                       " --population 4 --generations 2 --trials 1 --held-out-trials 1 "
                       "--threads 2 --quiet --out '" +
                       dir("a") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr(", mean_run_duration = "));
  const std::vector<std::string> rows = lines(slurp(dir_ / "a" / "generations.csv"));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0],
            "generation,best_theta,best_rho,best_mean_run_duration,best_fitness,mean_fitness,"
            "std_fitness,best_n,best_s,best_d,best_c,distinct,invalid,simulations,wall_seconds");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(std::count(rows[i].begin(), rows[i].end(), ','), 14) << rows[i];
    const std::string value = rows[i].substr(0, rows[i].find(',', rows[i].find(',', rows[i].find(',') + 1) + 1));
    const double duration = std::stod(rows[i].substr(value.size() + 1));
    EXPECT_GE(duration, 1.0);
    EXPECT_LE(duration, 20.0);
  }
  const nlohmann::json best = nlohmann::json::parse(slurp(dir_ / "a" / "best.json"));
  ASSERT_TRUE(best.contains("mean_run_duration")) << best.dump();
  for (const nlohmann::json& h : best["hall_of_fame"]) EXPECT_TRUE(h.contains("mean_run_duration"));
  for (const std::string& line : lines(slurp(dir_ / "a" / "evaluations.jsonl")))
    EXPECT_TRUE(nlohmann::json::parse(line).contains("mean_run_duration")) << line;
  const std::string config = slurp(dir_ / "a" / "config.toml");
  EXPECT_THAT(config, HasSubstr("[[parameters]]\nname = \"mean_run_duration\""));

  // The config.toml it wrote is accepted and repeats the run.
  const Result again = run("evolve '" + dir("a") + "/config.toml' --threads 1 --quiet --out '" + dir("b") + "'");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(without_wall(slurp(dir_ / "b" / "generations.csv")), without_wall(slurp(dir_ / "a" / "generations.csv")));
  EXPECT_EQ(slurp(dir_ / "b" / "evaluations.jsonl"), slurp(dir_ / "a" / "evaluations.jsonl"));
}

TEST_F(SpaceCli, EvolveStopsWhenEveryEvaluationOfItsFirstGenerationIsInvalidAndSaysWhy) {
  // An avoidance longer than the 30 s decision window is an invalid scenario: every genotype
  // scores nothing, so evolve stops after generation 0 with exit 2 and the reason, rather than
  // spend every generation on a search that sees only NaN.
  const std::string p = protocol("long_avoid.toml", R"(
[[parameters]]
name = "avoid_duration"
type = "integer"
range = [31, 40]
default = 35
)");
  const Result r = run("evolve " + p +
                       " --population 3 --generations 5 --trials 1 --held-out-trials 1 "
                       "--threads 1 --quiet --out '" +
                       dir("w") + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("every evaluation of generation 0 failed (3 of 3)"));
  EXPECT_THAT(r.output, HasSubstr("avoid_duration"));
  EXPECT_EQ(lines(slurp(dir_ / "w" / "generations.csv")).size(), 1u);  // the header alone
  EXPECT_FALSE(fs::exists(dir_ / "w" / "best.json"));

  // A valid space warns of nothing.
  const Result fine = run("evolve " + protocol("three.toml", kParameters) +
                          " --population 3 --generations 1 "
                          "--trials 1 --held-out-trials 1 --threads 1 --quiet --out '" +
                          dir("v") + "'");
  ASSERT_EQ(fine.status, 0) << fine.output;
  EXPECT_THAT(fine.output, ::testing::Not(HasSubstr("warning")));
}

TEST_F(SpaceCli, SigmaFlagSetsOneGenesSigmaAndAnUnknownNameIsRefused) {
  const std::string p = protocol("three.toml", kParameters);
  const Result r = run("evolve " + p +
                       " --population 2 --generations 1 --trials 1 --held-out-trials 1 "
                       "--sigma mean_run_duration=3.25,theta=0.2 --threads 2 --quiet --out '" +
                       dir("s") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string config = slurp(dir_ / "s" / "config.toml");
  EXPECT_THAT(config, HasSubstr("sigma = 3.25"));
  EXPECT_THAT(config, HasSubstr("sigma_theta = 0.2"));
  const Result bad = run("evolve " + p + " --sigma ir_threshold=1 --out '" + dir("t") + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("--sigma ir_threshold=1: no parameter 'ir_threshold'"));
}

TEST_F(SpaceCli, BadParametersTableIsOneLineNamingTheFileAndTheField) {
  const std::string p = protocol("bad.toml",
                                 "[[parameters]]\nname = \"mean_run_duration\"\nrange = [5.0, 1.0]\n"
                                 "default = 2.0\n");
  for (const std::string& command :
       {"evolve " + p + " --out '" + dir("x") + "'",
        "refine " + p + " --theta 1 --rho 600 --algorithm LN_SBPLX --budget 10",
        "landscape " + p + " --out '" + dir("l.csv") + "'", "evaluate " + p + " --theta 1 --rho 600"}) {
    const Result r = run(command);
    EXPECT_EQ(r.status, 2) << command << "\n" << r.output;
    EXPECT_EQ(lines(r.output).size(), 1u) << r.output;
    EXPECT_THAT(r.output, HasSubstr("bad.toml: parameters[0] (mean_run_duration).range = [5, 1]: must be two "
                                    "finite numbers with lo < hi"))
        << command;
  }
}

TEST_F(SpaceCli, RefineCompareAndLandscapeWorkOnTheThreeParameterSpace) {
  const std::string p = protocol("three.toml", kParameters);
  const Result refine = run("refine " + p +
                            " --trials 1 --threads 2 --theta 0.5 --rho 1000 --algorithm LN_NELDERMEAD "
                            "--budget 10 --held-out-trials 1 --out '" +
                            dir("r") + "'");
  ASSERT_EQ(refine.status, 0) << refine.output;
  EXPECT_THAT(slurp(dir_ / "r" / "evaluations.csv"),
              HasSubstr("index,phase,round,theta,log10_rho,rho,mean_run_duration,fitness,"));
  const nlohmann::json best = nlohmann::json::parse(slurp(dir_ / "r" / "best.json"));
  ASSERT_TRUE(best.contains("mean_run_duration"));
  EXPECT_EQ(best["start"]["mean_run_duration"], 5.0);  // --theta/--rho: the others at their defaults
  // The third gene is searched too: some of the initial simplex's evaluations leave the default duration.
  bool moved = false;
  for (const std::string& line : lines(slurp(dir_ / "r" / "evaluations.csv"))) {
    if (line.rfind("index", 0) == 0) continue;
    std::size_t at = 0;
    for (int field = 0; field < 6; ++field) at = line.find(',', at) + 1;  // column 6: mean_run_duration
    moved = moved || std::stod(line.substr(at)) != 5.0;
  }
  EXPECT_TRUE(moved) << slurp(dir_ / "r" / "evaluations.csv");

  const Result compare = run("compare " + p +
                             " --optimisers LN_SBPLX,cmaes --budget 8 --repeats 1 "
                             "--held-out-trials 1 --checkpoints 1 --trials 1 --threads 2 --out '" +
                             dir("c") + "'");
  ASSERT_EQ(compare.status, 0) << compare.output;
  EXPECT_THAT(slurp(dir_ / "c" / "runs.csv"), HasSubstr(",theta,log10_rho,rho,mean_run_duration,training_fitness,"));
  EXPECT_THAT(slurp(dir_ / "c" / "evaluations.csv"), HasSubstr(",theta,log10_rho,mean_run_duration,fitness,"));

  const Result landscape = run("landscape " + p +
                               " --theta 0.5:1:2 --log-rho 2:3:2 --trials 1 --threads 2 "
                               "--out '" +
                               dir("l.csv") + "'");
  ASSERT_EQ(landscape.status, 0) << landscape.output;
  const nlohmann::json meta = nlohmann::json::parse(slurp(dir_ / "l.csv.meta.json"));
  EXPECT_EQ(meta["fixed"]["mean_run_duration"], 5.0);
  EXPECT_EQ(lines(slurp(dir_ / "l.csv")).at(0).rfind("i,j,theta,log10_rho,rho,mean_run_duration,fitness,", 0), 0u);
}

TEST_F(SpaceCli, LandscapeSliceAlongTwoNamedParametersHoldsTheOthersAtTheirDefaultsAndResumes) {
  const std::string p = protocol("three.toml", kParameters);
  const std::string args = "landscape " + p +
                           " --slice mean_run_duration=2:10:3,theta=0.5:1:2 --trials 1 "
                           "--threads 2 --out '" +
                           dir("s.csv") + "'";
  const Result r = run(args);
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<std::string> rows = lines(slurp(dir_ / "s.csv"));
  ASSERT_EQ(rows.size(), 7u);
  // i indexes mean_run_duration (2, 6, 10), j indexes theta (0.5, 1); rho stays at 600.
  EXPECT_EQ(rows[1].rfind("0,0,0.5,2.7781512503836434,600,2,", 0), 0u) << rows[1];
  EXPECT_EQ(rows[6].rfind("2,1,1,2.7781512503836434,600,10,", 0), 0u) << rows[6];
  const nlohmann::json meta = nlohmann::json::parse(slurp(dir_ / "s.csv.meta.json"));
  EXPECT_EQ(meta["slice"], "mean_run_duration=2:10:3,theta=0.5:1:2");
  EXPECT_EQ(meta["fixed"], nlohmann::json({{"rho", 600.0}}));
  const Result again = run(args);
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("0 of 6 points to evaluate"));

  const Result bad = run("landscape " + p + " --slice theta=0:1:2,ir_threshold=1:2:2 --out '" + dir("b.csv") + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("--slice ir_threshold=1:2:2: 'ir_threshold' is not a parameter of the space "
                                    "(theta, rho, mean_run_duration)"));
  const Result outside =
      run("landscape " + p + " --slice theta=0:1:2,mean_run_duration=0:30:2 --out '" + dir("b.csv") + "'");
  EXPECT_EQ(outside.status, 2);
  EXPECT_THAT(outside.output, HasSubstr("must lie in mean_run_duration's gene range [1, 20]"));
  const Result huge = run("landscape " + p + " --slice theta=0:1:100000,rho=0:9:100000 --out '" + dir("b.csv") + "'");
  EXPECT_EQ(huge.status, 2);
  EXPECT_THAT(huge.output, HasSubstr("--slice: a 100000 × 100000 grid has 10000000000 points: at most 1000000"));
}

TEST_F(SpaceCli, IraceSetupDeclaresTheExtraParameterAndTheRunnerAppliesIt) {
  const std::string p = protocol("three.toml", kParameters);
  const Result setup = run("irace-setup " + p + " --trials 2 --out '" + dir("irace") + "'");
  ASSERT_EQ(setup.status, 0) << setup.output;
  const std::string parameters = slurp(dir_ / "irace" / "parameters.txt");
  EXPECT_THAT(parameters, HasSubstr("theta       \"--theta=\"       r     (0, 1)\n"));  // the paper's lines
  EXPECT_THAT(parameters, HasSubstr("mean_run_duration \"--mean_run_duration=\" r     (1, 20)\n"));
  const std::string runner =
      "irace-runner 1 1 0 larger/0 --protocol '" + dir("irace") + "/protocol.toml' --theta=1 --log10-rho=2.78";
  const Result fine = run(runner + " --mean_run_duration=2.5");
  ASSERT_EQ(fine.status, 0) << fine.output;
  EXPECT_EQ(fine.output.find("invalid"), std::string::npos) << fine.output;
  // A decision period that is not a whole number of control steps reaches the scenario's check.
  const Result invalid = run(runner + " --decision_period=30.05");
  ASSERT_EQ(invalid.status, 0) << invalid.output;
  EXPECT_THAT(invalid.output, HasSubstr("invalid evaluation"));
  EXPECT_THAT(invalid.output, HasSubstr("decision_period"));
}

}  // namespace
