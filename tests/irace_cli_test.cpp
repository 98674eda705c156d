// irace end to end (SWARMTUNE_BINARY, experiments/irace/README.md): irace's target-runner contract — one cost on
// stdout, −fitness of the instance's one trial (the very trial `evaluate --trials 1` scores as
// that variant's first), the same with --rho or --log10-rho and through the generated
// target-runner script — and every bad argument refused with one line naming it and exit 2; and
// `compare --optimisers irace` within its budget, repeatable, answering inside the box (skipped,
// saying why, without R's irace).

#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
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
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kProtocol = std::string(SWARMTUNE_SOURCE_DIR) + "/tests/support/small_protocol.toml";

class IraceCli : public swarmtune::test::TempDirTest {
 protected:
  IraceCli() : TempDirTest("swarmtune_irace_") {}
  void SetUp() override {
    if (!swarmtune::test::have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
  static std::string runner(const std::string& args) {
    return "irace-runner --protocol '" + kProtocol + "' --seed 4 " + args;
  }
};

// The one number a successful runner call prints; fails the test otherwise.
double cost_of(const Result& r) {
  EXPECT_EQ(r.status, 0) << r.output;
  const std::vector<std::string> out = lines(r.output);
  EXPECT_EQ(out.size(), 1u) << r.output;
  return out.empty() ? std::nan("") : std::stod(out.front());
}

TEST_F(IraceCli, RunnerPrintsMinusTheFitnessOfThatOneTrial) {
  const Result json = run("evaluate '" + kProtocol + "' --trials 1 --seed 4 --theta 0.3 --rho 2000 --threads 1 --json");
  ASSERT_EQ(json.status, 0) << json.output;
  const nlohmann::json e = nlohmann::json::parse(json.output);
  const double larger = cost_of(run(runner("7 1 123 larger/0 --theta=0.3 --rho=2000")));
  const double smaller = cost_of(run(runner("7 2 123 smaller/0 --theta=0.3 --rho=2000")));
  EXPECT_EQ(larger, -e["variants"][0]["fitness"].get<double>());
  EXPECT_EQ(smaller, -e["variants"][1]["fitness"].get<double>());
  EXPECT_LE(larger, 0.0);
  EXPECT_GE(larger, -1.0);
}

TEST_F(IraceCli, RunnerIsDeterministicAndIgnoresIracesSeed) {
  const std::string a = run(runner("1 1 5 larger/1 --theta=0.8 --log10-rho=3")).output;
  EXPECT_EQ(run(runner("2 9 77 larger/1 --theta 0.8 --log10-rho 3")).output, a);
  EXPECT_EQ(run(runner("1 1 5 larger/1 --theta=0.8 --rho=1000")).output, a);
  const double other = cost_of(run(runner("1 1 5 smaller/1 --theta=0.8 --log10-rho=3")));
  EXPECT_TRUE(std::isfinite(other));
}

TEST_F(IraceCli, RunnerRefusesEachBadArgumentWithOneLine) {
  const struct {
    std::string args, needle;
  } cases[] = {
      {"1 1 5 --theta=0.5 --log10-rho=2",
       "3 positional arguments given, expected 4: CONFIG_ID INSTANCE_ID SEED INSTANCE"},
      {"1 1 5 larger/0 6 --theta=0.5 --log10-rho=2", "5 positional arguments given"},
      {"x 1 5 larger/0 --theta=0.5 --log10-rho=2", "CONFIG_ID = 'x': must be a whole number >= 1"},
      {"1 0 5 larger/0 --theta=0.5 --log10-rho=2", "INSTANCE_ID = '0': must be a whole number >= 1"},
      {"1 1 -5 larger/0 --theta=0.5 --log10-rho=2", "SEED = '-5': must be a whole number >= 0"},
      {"1 1 5 larger --theta=0.5 --log10-rho=2", "INSTANCE = 'larger': no '/'"},
      {"1 1 5 medium/0 --theta=0.5 --log10-rho=2",
       "no variant 'medium'; an instance is VARIANT/TRIAL with protocol small's variants larger (trials 0 to 1), "
       "smaller (trials 0 to 1)"},
      {"1 1 5 larger/2 --theta=0.5 --log10-rho=2", "INSTANCE = 'larger/2': trial 2 is out of range"},
      {"1 1 5 larger/x --theta=0.5 --log10-rho=2", "trial 'x' is not a whole number"},
      {"1 1 5 larger/0 --log10-rho=2", "--theta is missing"},
      {"1 1 5 larger/0 --theta=1.5 --log10-rho=2", "--theta = 1.5: must be a finite number in [0, 1]"},
      {"1 1 5 larger/0 --theta=0.5", "give exactly one of --log10-rho=G"},
      {"1 1 5 larger/0 --theta=0.5 --rho=1 --log10-rho=0", "give exactly one of --log10-rho=G"},
      {"1 1 5 larger/0 --theta=0.5 --rho=-3", "--rho = -3: must be a finite number >= 0"},
  };
  for (const auto& c : cases) {
    const Result r = run(runner(c.args));
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    const std::vector<std::string> out = lines(r.output);
    ASSERT_EQ(out.size(), 1u) << c.args << "\n" << r.output;
    EXPECT_THAT(out.front(), StartsWith("swarmtune: error: ")) << c.args;
    EXPECT_THAT(out.front(), HasSubstr(c.needle)) << c.args;
  }
  const Result missing = run("irace-runner --protocol /nonexistent.toml 1 1 5 larger/0 --theta=0.5 --rho=1");
  EXPECT_EQ(missing.status, 2);
  EXPECT_THAT(missing.output, HasSubstr("/nonexistent.toml"));
}

TEST_F(IraceCli, SetupWritesAScenarioWhoseRunnerGivesTheSameCost) {
  const fs::path out = dir_ / "irace";
  const Result r = run("irace-setup '" + kProtocol + "' --seed 4 --budget 300 --out '" + out.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* name : {"parameters.txt", "scenario.txt", "instances.txt", "protocol.toml", "target-runner"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  EXPECT_EQ(lines(slurp(out / "instances.txt")),
            (std::vector<std::string>{"larger/0", "smaller/0", "larger/1", "smaller/1"}));
  const std::string scenario = slurp(out / "scenario.txt");
  EXPECT_THAT(scenario, HasSubstr("maxExperiments = 300\n"));
  EXPECT_THAT(scenario, HasSubstr("deterministic = 1\n"));
  const std::string parameters = slurp(out / "parameters.txt");
  EXPECT_THAT(parameters, HasSubstr("theta       \"--theta=\"       r     (0, 1)"));
  EXPECT_THAT(parameters, HasSubstr("log10_rho   \"--log10-rho=\"   r     (0, 9)"));
  struct stat st {};
  ASSERT_EQ(stat((out / "target-runner").c_str(), &st), 0);
  EXPECT_TRUE(st.st_mode & S_IXUSR);
  // irace's call of the script, and the same call of the binary directly.
  Result script;
  {
    const std::string command =
        "'" + (out / "target-runner").string() + "' 3 2 99 smaller/1 --theta=0.25 --log10-rho=5.5 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    char buffer[256];
    for (std::size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) script.output.append(buffer, n);
    script.status = WEXITSTATUS(pclose(pipe));
  }
  EXPECT_EQ(cost_of(script), cost_of(run(runner("3 2 99 smaller/1 --theta=0.25 --log10-rho=5.5"))));
}

TEST_F(IraceCli, SetupRefusesATooSmallBudgetAndBadVariantNames) {
  const Result small = run("irace-setup '" + kProtocol + "' --budget 50 --out '" + (dir_ / "x").string() + "'");
  EXPECT_EQ(small.status, 2);
  EXPECT_THAT(small.output, HasSubstr("--budget = 50: irace needs at least 96 experiments"));
  const fs::path bad = dir_ / "bad.toml";
  std::string text = slurp(kProtocol);
  text.replace(text.find("name = \"larger\""), 15, "name = \"big one\"");
  { std::ofstream(bad) << text; }
  const Result r = run("irace-setup '" + bad.string() + "' --out '" + (dir_ / "y").string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("variant name 'big one' cannot be an irace instance name"));
}

bool have_irace() {
  return std::system(
             "Rscript --vanilla -e 'suppressPackageStartupMessages(library(irace))' "
             ">/dev/null 2>&1") == 0;
}

// The rows of a CSV whose first cell is `first`, split into cells.
std::vector<std::vector<std::string>> rows_of(const std::string& csv, const std::string& first) {
  std::vector<std::vector<std::string>> out;
  for (const std::string& line : lines(csv)) {
    std::vector<std::string> cells;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    if (!cells.empty() && cells.front() == first) out.push_back(cells);
  }
  return out;
}

TEST_F(IraceCli, CompareRunsIraceWithinTheBudgetRepeatablyAndAnswersInTheBox) {
  if (!have_irace()) GTEST_SKIP() << "Rscript with R's irace is not installed (Debian's r-cran-irace)";
  // Twice, on 1 and on 2 threads: the files must be the same bytes.
  const std::string base = "compare '" + kProtocol +
                           "' --optimisers irace,LN_SBPLX --budget 120 "
                           "--repeats 2 --held-out-trials 2 --seed 3 ";
  const Result a = run(base + "--threads 1 --out '" + dir("a") + "'");
  ASSERT_EQ(a.status, 0) << a.output;
  const Result b = run(base + "--threads 2 --out '" + dir("b") + "'");
  ASSERT_EQ(b.status, 0) << b.output;
  EXPECT_EQ(slurp(dir_ / "a" / "runs.csv"), slurp(dir_ / "b" / "runs.csv"));
  EXPECT_EQ(slurp(dir_ / "a" / "evaluations.csv"), slurp(dir_ / "b" / "evaluations.csv"));

  // evaluations.csv: optimiser,repeat,index,phase,round,theta,log10_rho,fitness,valid,simulations,cumulative
  const auto experiments = rows_of(slurp(dir_ / "a" / "evaluations.csv"), "irace");
  for (const char* repeat : {"0", "1"}) {
    long count = 0, last = 0;
    for (const auto& e : experiments) {
      if (e[1] != repeat) continue;
      ++count;
      EXPECT_EQ(e[3], "irace");
      EXPECT_EQ(e[9], "1");           // one simulation per experiment
      EXPECT_LT(std::stol(e[4]), 4);  // the instance: 4 trials in the protocol
      last = std::stol(e[10]);
      EXPECT_EQ(last, count);
    }
    EXPECT_GE(count, 96) << "repeat " << repeat;  // irace's minimum, all of it logged
    EXPECT_LE(last, 120) << "repeat " << repeat;  // never over the budget
  }
  // runs.csv: optimiser,repeat,start_theta,start_log10_rho,checkpoint,simulations,theta,log10_rho,...
  const auto answers = rows_of(slurp(dir_ / "a" / "runs.csv"), "irace");
  ASSERT_FALSE(answers.empty());
  bool final_seen = false;
  for (const auto& r : answers) {
    const double theta = std::stod(r[6]), gene = std::stod(r[7]);
    EXPECT_GE(theta, 0.0);
    EXPECT_LE(theta, 1.0);
    EXPECT_GE(gene, 0.0);
    EXPECT_LE(gene, 9.0);
    final_seen = final_seen || r[4] == "4";
  }
  EXPECT_TRUE(final_seen) << "no answer at the end of the budget";
  const nlohmann::json summary = nlohmann::json::parse(slurp(dir_ / "a" / "compare.json"));
  EXPECT_LE(summary["training_simulations"].get<long>(), 2 * 2 * 120);
}

// irace over a program (compare --objective-command): an experiment is one run of it, instance k
// the seed of run k of round 0; a run that fails is the worst cost there is, not 0 (a program's
// fitness has no floor). Here every valid run scores below 0 (−5 − θ, best at θ = 0) and θ > 0.5
// fails: were a failure cost 0, irace would prefer it and answer θ > 0.5.
TEST_F(IraceCli, CompareRacesAProgramsRunsAndRanksAFailingRunWorstOfAll) {
  if (!have_irace()) GTEST_SKIP() << "Rscript with R's irace is not installed (Debian's r-cran-irace)";
  const fs::path program = dir_ / "negative.sh";
  std::ofstream(program) << "#!/bin/sh\n# $2 is theta (its space's one parameter): fails above 0.5, else -5 - theta\n"
                            "exec awk -v t=\"$2\" 'BEGIN { if (t > 0.5) exit 3; printf \"%.17g\\n\", -5 - t }'\n";
  ::chmod(program.c_str(), 0755);
  std::ofstream(dir_ / "theta.toml") << "[[parameters]]\nname = \"theta\"\nrange = [0.0, 1.0]\n";
  const Result r =
      run("compare --objective-command '" + program.string() + "' --space '" + dir("theta.toml") +
          "' --optimisers irace --budget 150 --repeats 1 --held-out-trials 2 --seed 3 --out '" + dir("p") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  // evaluations.csv: optimiser,repeat,index,phase,round,theta,fitness,valid,simulations,cumulative
  const auto experiments = rows_of(slurp(dir_ / "p" / "evaluations.csv"), "irace");
  long last = 0, failed = 0;
  for (const auto& e : experiments) {
    EXPECT_EQ(e[8], "1");             // one run per experiment
    EXPECT_LT(std::stol(e[4]), 100);  // the instance: one of the program's 100 seeds
    failed += e[7] == "0";
    last = std::stol(e[9]);
  }
  EXPECT_GE(experiments.size(), 96u);
  EXPECT_LE(last, 150);
  EXPECT_GT(failed, 0) << "irace never tried theta > 0.5: the test shows nothing";
  const auto answers = rows_of(slurp(dir_ / "p" / "runs.csv"), "irace");
  ASSERT_FALSE(answers.empty());
  // runs.csv: optimiser,repeat,start_theta,checkpoint,simulations,theta,...
  EXPECT_LE(std::stod(answers.back()[5]), 0.5) << "irace's final elite is in the failing half";
}

TEST_F(IraceCli, CompareRefusesABudgetBelowIracesMinimumAndAMissingRscript) {
  const Result small = run("compare '" + kProtocol + "' --optimisers irace --budget 95 --out '" + dir("s") + "'");
  EXPECT_NE(small.status, 0);
  ASSERT_EQ(lines(small.output).size(), 1u) << small.output;
  EXPECT_THAT(small.output, HasSubstr("--budget = 95: irace needs at least 96 experiments"));
  const Result missing = run("compare '" + kProtocol +
                             "' --optimisers irace --budget 100 --repeats 1 "
                             "--rscript /nonexistent/Rscript --out '" +
                             dir("m") + "'");
  EXPECT_NE(missing.status, 0);
  const std::vector<std::string> out = lines(missing.output);
  ASSERT_FALSE(out.empty());
  EXPECT_THAT(out.back(), StartsWith("swarmtune: error: irace: cannot start '/nonexistent/Rscript --vanilla"));
}

}  // namespace
