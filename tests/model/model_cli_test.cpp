// End-to-end: `swarmtune model ...` through the real binary (SWARMTUNE_BINARY). Skipped when the
// binary has not been built yet (model_tests does not depend on it, so the library tests build
// on their own); a full build always has it.

#include <algorithm>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/cli.h"

namespace {

using swarmtune::test::have_binary;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;

class ModelCli : public swarmtune::test::TempDirTest {
 protected:
  ModelCli() : TempDirTest("swarmtune_model_cli_") {}
  void SetUp() override {
    if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
};

TEST_F(ModelCli, OdeWritesTheTraceColumns) {
  const auto out = dir_ / "trace.csv";
  const Result r =
      run("model ode --robots 10 --radii 0.25,0.4 --duration 100 --sample-period 50 --out '" + out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string csv = slurp(out);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,outside,r0,r1");
  EXPECT_EQ(csv.substr(csv.find('\n') + 1, 9), "0,10,0,0\n");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);  // header + t = 0, 50, 100
}

TEST_F(ModelCli, SsaWithTheSameSeedWritesTheSameBytes) {
  const std::string args = "model ssa --robots 10 --radii 0.25,0.3 --duration 36000 --sample-period 60 --seed 5";
  const Result a = run(args), b = run(args),
               c = run("model ssa --robots 10 --radii 0.25,0.3 --duration 36000 --sample-period 60 --seed 6");
  ASSERT_EQ(a.status, 0) << a.output;
  EXPECT_EQ(a.output, b.output);
  EXPECT_NE(a.output, c.output);
}

TEST_F(ModelCli, ThetaIsARateUnderModelAndSaysSo) {
  const Result r = run("model ode --radii 0.25 --theta 0.01");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, "swarmtune: error: ode: unknown option --theta (did you mean --theta-rate?)\n");
}

TEST_F(ModelCli, FixedPointsListsEachWithItsStability) {
  const Result r = run("model fixed-points --robots 10 --radii 0.25,0.25");
  ASSERT_EQ(r.status, 0) << r.output;
  // The settings first (stderr), then the CSV.
  EXPECT_EQ(r.output.rfind("model fixed-points: N = 10, r0 = 0.25 m, r1 = 0.25 m; θ = 0.01 s^-1, ρ = 1667", 0), 0u)
      << r.output;
  EXPECT_NE(r.output.find("\npoint,r0,r1,outside,stability,favoured,eigenvalues\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(",unstable,"), std::string::npos);
  std::size_t stable = 0;
  for (std::size_t p = 0; (p = r.output.find(",stable,", p)) != std::string::npos; ++p) ++stable;
  EXPECT_EQ(stable, 2u);
}

TEST_F(ModelCli, BadParametersAreOneLineNamingTheFlag) {
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {
           Case{"model ode --radii 0.25,-0.2", "swarmtune: error: radii[1] = -0.2: must be > 0\n"},
           Case{"model ssa --radii 0.25,0.3 --capacity-of 2",
                "swarmtune: error: --capacity-of = 2: must be 0..1 (the resource, r0 first, whose capacity equals "
                "the group size)\n"},
           Case{"model fixed-points --radii 0.25 --mu -1", "swarmtune: error: mu = -1: must be > 0\n"},
           Case{"model ode --radii 0.25 --theta-rate inf",
                "swarmtune: error: theta = inf: must be a finite number >= 0\n"},
           Case{"model ode --radii 0.25 --entry volume",
                "swarmtune: error: --entry = \"volume\": must be one of perimeter, area, constant\n"},
           Case{"model fig1 --trials 0 --out /tmp/unused", "swarmtune: error: trials = 0: must be in [1, 1e8]\n"},
       }) {
    const Result r = run(c.args);
    EXPECT_EQ(r.status, 2) << c.args;
    EXPECT_EQ(r.output, c.message) << c.args;
  }
}

TEST_F(ModelCli, Fig1WritesTheSweepBifurcationAndConfig) {
  const Result r = run("model fig1 --trials 50 --points 5 --bifurcation-points 5 --out '" + dir_.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string sweep = slurp(dir_ / "fig1.csv");
  EXPECT_EQ(std::count(sweep.begin(), sweep.end(), '\n'), 6);
  EXPECT_EQ(sweep.rfind("robots,duration_s,ratio,", 0), 0u);
  EXPECT_FALSE(slurp(dir_ / "bifurcation.csv").empty());
  EXPECT_NE(slurp(dir_ / "config.json").find("\"trials\": 50"), std::string::npos);
}

}  // namespace
