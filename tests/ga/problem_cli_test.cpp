// End to end (SWARMTUNE_BINARY): a program's problem is its own space and nothing else. The program
// tests/support/mixed_objective.py takes two reals x and y, an integer n and a categorical kind
// (tests/support/mixed_space.toml), no theta or rho, and exits 3 if it is passed anything else;
// evolve, refine (LN_SBPLX and cmaes) and compare run it, every run receives exactly its
// parameters, and every file speaks its names. An objective that fails every time stops early.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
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
using ::testing::Not;

const std::string kSource = SWARMTUNE_SOURCE_DIR;
const std::string kProgram = kSource + "/tests/support/mixed_objective.py";
const std::string kSpace = kSource + "/tests/support/mixed_space.toml";

class ProblemCli : public swarmtune::test::TempDirTest {
 protected:
  ProblemCli() : TempDirTest("swarmtune_problem_cli_") {}
  void SetUp() override {
    if (!swarmtune::test::have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
  // The flags of a program run whose every argument list goes into dir_/args.log.
  std::string program_flags() const {
    return "--objective-command 'SWARMTUNE_TEST_ARGS_LOG=" + dir("args.log") + " " + kProgram + "' --space '" + kSpace +
           "' ";
  }
  // Every logged run had exactly x, y, n (a whole number), kind (a choice) and seed, in the space's
  // order; returns how many runs there were.
  std::size_t check_arguments() const {
    const std::regex shape(R"(--x -?[0-9.e+-]+ --y -?[0-9.e+-]+ --n [0-6] --kind [abc] --seed [0-9]+)");
    const std::vector<std::string> runs = lines(slurp(dir_ / "args.log"));
    for (const std::string& line : runs) EXPECT_TRUE(std::regex_match(line, shape)) << line;
    return runs.size();
  }
};

TEST_F(ProblemCli, EvolveTunesAProgramsOwnParametersAndItsFilesUseTheirNames) {
  const Result r = run("evolve " + program_flags() +
                       "--population 12 --generations 4 --reevaluate-top 3 --hall-of-fame 2 --threads 2 --quiet "
                       "--out '" +
                       dir("run") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(check_arguments(), 40u);
  EXPECT_THAT(r.output, HasSubstr("best: x = "));
  EXPECT_THAT(r.output, HasSubstr(", kind = "));
  EXPECT_THAT(r.output, Not(HasSubstr("theta")));
  const std::vector<std::string> rows = lines(slurp(dir_ / "run" / "generations.csv"));
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0],
            "generation,best_x,best_y,best_n,best_kind,best_fitness,mean_fitness,std_fitness,distinct,invalid,"
            "simulations,wall_seconds");
  const nlohmann::json best = nlohmann::json::parse(slurp(dir_ / "run" / "best.json"));
  for (const char* key : {"x", "y", "n", "kind"}) EXPECT_TRUE(best.contains(key)) << best.dump();
  // No paper gene and none of the simulator's counts (s, d, c; n is the program's own parameter).
  for (const char* key : {"theta", "rho", "rho_gene", "s", "d", "c"}) EXPECT_FALSE(best.contains(key)) << key;
  EXPECT_TRUE(best["kind"].is_string());
  EXPECT_EQ(best["n"].get<double>(), std::round(best["n"].get<double>()));
  for (const std::string& line : lines(slurp(dir_ / "run" / "evaluations.jsonl"))) {
    const nlohmann::json e = nlohmann::json::parse(line);
    EXPECT_FALSE(e.contains("theta")) << line;
    EXPECT_FALSE(e.contains("c")) << line;
    EXPECT_TRUE(e["kind"].is_string()) << line;
  }
  // The held-out stage follows the training budget: a tenth of its 12 × 4 runs over the 3
  // finalists is 1.6, so 2 runs each.
  EXPECT_EQ(best["held_out_runs"].get<int>(), 2) << best.dump();

  // refine from the GA's answer, by the answer's own names.
  const Result from =
      run("refine " + program_flags() + "--from '" + dir("run") +
          "/best.json' --algorithm LN_SBPLX --budget 40 --held-out-trials 2 --quiet --out '" + dir("from") + "'");
  ASSERT_EQ(from.status, 0) << from.output;
  EXPECT_THAT(slurp(dir_ / "from" / "refine.json"), HasSubstr("\"kind\": "));
}

TEST_F(ProblemCli, RefineWithSimplexAndCmaesSendsOnlyTheSpacesParameters) {
  for (const char* algorithm : {"LN_SBPLX", "cmaes"}) {
    const std::string out = dir(std::string("refine-") + algorithm);
    const Result r = run("refine " + program_flags() + "--start x=1,kind=c --algorithm " + algorithm +
                         " --budget 60 --held-out-trials 3 --threads 2 --quiet --out '" + out + "'");
    ASSERT_EQ(r.status, 0) << algorithm << ": " << r.output;
    EXPECT_THAT(r.output, HasSubstr("from x 1, y 0, n 1, kind c")) << r.output;
    const std::vector<std::string> rows = lines(slurp(fs::path(out) / "evaluations.csv"));
    ASSERT_GT(rows.size(), 1u);
    EXPECT_EQ(rows[0], "index,phase,round,x,y,n,kind,fitness,valid,simulations,cumulative");
    const nlohmann::json best = nlohmann::json::parse(slurp(fs::path(out) / "best.json"));
    EXPECT_FALSE(best.contains("theta")) << best.dump();
    EXPECT_TRUE(best["start"].contains("kind")) << best.dump();
    EXPECT_EQ(best["start"]["kind"], "c");
  }
  // Every training run (best.json's simulations) and the 3 held-out ones of each refine, with
  // exactly the space's arguments.
  std::size_t runs = 0;
  for (const char* algorithm : {"LN_SBPLX", "cmaes"})
    runs += nlohmann::json::parse(slurp(dir_ / (std::string("refine-") + algorithm) / "best.json"))["simulations"]
                .get<std::size_t>() +
            3;
  EXPECT_EQ(check_arguments(), runs);
  // The paper's start flags and an unknown --start name are refused, naming them.
  const Result theta = run("refine " + program_flags() + "--theta 0.5 --rho 10 --algorithm LN_SBPLX --budget 5");
  EXPECT_EQ(theta.status, 2);
  EXPECT_THAT(theta.output, HasSubstr("--start NAME=VALUE"));
  const Result unknown = run("refine " + program_flags() + "--start z=1 --algorithm LN_SBPLX --budget 5");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_THAT(unknown.output, HasSubstr("--start z=1: no parameter 'z' in the space (names: x, y, n, kind)"));
  const Result choice = run("refine " + program_flags() + "--start kind=d --algorithm LN_SBPLX --budget 5");
  EXPECT_EQ(choice.status, 2);
  EXPECT_THAT(choice.output, HasSubstr("kind must be one of its choices (a, b, c)"));
}

TEST_F(ProblemCli, CompareRunsOptimisersOnAProgramAndItsTablesUseItsNames) {
  const Result r = run("compare " + program_flags() +
                       "--optimisers ga,LN_SBPLX,cmaes --budget 40 --repeats 2 --held-out-trials 2 --checkpoints 1 "
                       "--ga-population 8 --threads 2 --out '" +
                       dir("cmp") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(check_arguments(), 200u);
  EXPECT_EQ(lines(slurp(dir_ / "cmp" / "runs.csv"))[0],
            "optimiser,repeat,start_x,start_y,start_n,start_kind,checkpoint,simulations,x,y,n,kind,training_fitness,"
            "held_out_fitness");
  EXPECT_EQ(lines(slurp(dir_ / "cmp" / "table.csv"))[0],
            "optimiser,runs,median,q1,q3,iqr,share_within_delta,median_x,median_y,median_n");
  const std::string summary = slurp(dir_ / "cmp" / "compare.json");
  EXPECT_THAT(summary, Not(HasSubstr("\"region\"")));
  EXPECT_THAT(summary, HasSubstr("\"parameters\""));
}

TEST_F(ProblemCli, AnObjectiveThatAlwaysFailsStopsInItsFirstGenerationWithItsReason) {
  const std::string failing = "--objective-command 'echo broken-setup >&2; exit 3' --space '" + kSpace + "' ";
  const Result evolve =
      run("evolve " + failing + "--population 8 --generations 50 --threads 2 --quiet --out '" + dir("e") + "'");
  EXPECT_EQ(evolve.status, 2) << evolve.output;
  EXPECT_THAT(evolve.output, HasSubstr("every evaluation of generation 0 failed (8 of 8)"));
  EXPECT_THAT(evolve.output, HasSubstr("exit status 3; stderr: broken-setup"));
  EXPECT_FALSE(fs::exists(dir_ / "e" / "best.json"));
  // Nothing past generation 0 ran: the csv holds its header alone.
  EXPECT_EQ(lines(slurp(dir_ / "e" / "generations.csv")).size(), 1u);
  // Values that are finite one by one but whose mean overflows are an invalid evaluation saying so.
  const Result huge = run("refine --objective-command 'echo 1e308 #' --space '" + kSpace +
                          "' --algorithm LN_SBPLX --budget 4 --objective-trials 2 --quiet");
  EXPECT_EQ(huge.status, 2) << huge.output;
  EXPECT_THAT(huge.output, HasSubstr("the mean of its 2 runs' values is not a finite number"));
  const Result refine = run("refine " + failing + "--algorithm LN_SBPLX --budget 1000 --quiet");
  EXPECT_EQ(refine.status, 2) << refine.output;
  EXPECT_THAT(refine.output, HasSubstr("the first 10 evaluations all failed"));
  EXPECT_THAT(refine.output, HasSubstr("broken-setup"));
}

TEST_F(ProblemCli, ASpaceFileThatDeclaresNothingOrMisspellsItsTableIsRefusedNamingIt) {
  const auto refused = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir(name)) << text;
    return run("evolve --objective-command true --space '" + dir(name) + "' --generations 1 --out '" + dir("o") + "'");
  };
  const Result misspelt = refused("misspelt.toml", "[[parameter]]\nname = \"x\"\nrange = [0.0, 1.0]\n");
  EXPECT_EQ(misspelt.status, 2);
  EXPECT_THAT(misspelt.output, HasSubstr("misspelt.toml: unknown table 'parameter'"));
  EXPECT_THAT(misspelt.output, HasSubstr("(did you mean 'parameters'?)"));
  const Result empty = refused("empty.toml", "");
  EXPECT_EQ(empty.status, 2);
  EXPECT_THAT(empty.output, HasSubstr("empty.toml: declares no parameter"));
  const Result no_space = run("evolve --objective-command true --generations 1 --out '" + dir("o") + "'");
  EXPECT_EQ(no_space.status, 2);
  EXPECT_THAT(no_space.output, HasSubstr("--objective-command needs --space FILE.toml"));
  const Result blank = run("evolve --objective-command '' --generations 1 --out '" + dir("o") + "'");
  EXPECT_EQ(blank.status, 2);
  EXPECT_THAT(blank.output, HasSubstr("--objective-command = '': give the program to run"));
  const Result no_choices = refused("choices.toml", "[[parameters]]\nname = \"k\"\ntype = \"categorical\"\n");
  EXPECT_EQ(no_choices.status, 2);
  EXPECT_THAT(no_choices.output, HasSubstr("parameters[0] (k).choices is missing"));
}

TEST_F(ProblemCli, AChoiceReachesTheProgramAsOneWordWhateverItHoldsAndAFileKeyIsNoParameterName) {
  const std::string program = dir("echo_choice.sh");
  std::ofstream(program) << "#!/bin/sh\n[ \"$1\" = --k ] && [ \"$3\" = --seed ] || exit 3\nprintf '%s\\n' \"$2\" >> '"
                         << dir("choices.log") << "'\necho 1\n";
  fs::permissions(program, fs::perms::owner_all);
  std::ofstream(dir("shell.toml")) << "[[parameters]]\nname = \"k\"\ntype = \"categorical\"\n"
                                      "choices = [\"a&b\", \"x|y\", \"<t>;$HOME\"]\n";
  const Result r = run("refine --objective-command '" + program + "' --space '" + dir("shell.toml") +
                       "' --algorithm ga --ga-population 6 --budget 12 --held-out-trials 1 --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<std::string> got = lines(slurp(dir_ / "choices.log"));
  ASSERT_FALSE(got.empty());
  for (const std::string& choice : got)
    EXPECT_TRUE(choice == "a&b" || choice == "x|y" || choice == "<t>;$HOME") << choice;
  std::ofstream(dir("reserved.toml")) << "[[parameters]]\nname = \"fitness\"\nrange = [0.0, 1.0]\n";
  const Result reserved =
      run("refine --objective-command true --space '" + dir("reserved.toml") + "' --algorithm LN_SBPLX --budget 5");
  EXPECT_EQ(reserved.status, 2);
  EXPECT_THAT(reserved.output, HasSubstr("parameters[0].name = 'fitness': a program's parameter name"));
}

}  // namespace
