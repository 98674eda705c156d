// End-to-end tests of `swarmtune evolve` (SWARMTUNE_BINARY) on the robot engine, kept tiny
// (4 genotypes, 1 + 1 trials): the run directory's files, bad configuration reported as one line
// naming the field, and Ctrl-C → checkpoint → resume giving the uninterrupted run's bytes.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::signal_when;
using swarmtune::test::slurp;
using swarmtune::test::spawn;
using swarmtune::test::without_wall;

long count_lines(const fs::path& p) {
  const std::string text = slurp(p);
  return static_cast<long>(std::count(text.begin(), text.end(), '\n'));
}

class EvolveCli : public swarmtune::test::TempDirTest {
 protected:
  EvolveCli() : TempDirTest("swarmtune_evolve_") {}
};

const std::string kTiny = "--population 4 --trials 1 --held-out-trials 1 --threads 2 ";

TEST_F(EvolveCli, WritesTheRunDirectoryAndPrintsWhereThetaAndRhoLanded) {
  const Result r = run("evolve " + kTiny + "--generations 2 --out '" + (dir_ / "a").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("best: theta = "), std::string::npos) << r.output;
  for (const char* f : {"config.toml", "generations.csv", "evaluations.jsonl", "best.json", "checkpoint.json"})
    EXPECT_TRUE(fs::exists(dir_ / "a" / f)) << f;
  EXPECT_EQ(count_lines(dir_ / "a" / "generations.csv"), 3);
  const std::string config = slurp(dir_ / "a" / "config.toml");
  EXPECT_NE(config.find("name = 'paper'"), std::string::npos) << config;
  EXPECT_NE(config.find("population = 4"), std::string::npos);
  EXPECT_NE(config.find("engine = \"robot\""), std::string::npos);
}

TEST_F(EvolveCli, BadConfigurationIsOneLineNamingTheField) {
  const Result r = run("evolve --population 1 --out '" + (dir_ / "a").string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("swarmtune: error: ga.population = 1: must be an integer in [2, 1000000]"), std::string::npos)
      << r.output;
  const Result resume = run("evolve --resume --out '" + (dir_ / "none").string() + "'");
  EXPECT_EQ(resume.status, 2);
  EXPECT_NE(resume.output.find("no checkpoint.json in"), std::string::npos) << resume.output;
}

TEST_F(EvolveCli, CtrlCCheckpointsSaysHowToResumeAndTheResumedRunMatches) {
  const fs::path stopped = dir_ / "stopped";
  const std::string log = (dir_ / "stopped.log").string();
  const pid_t pid = spawn({"evolve", "--population", "4", "--trials", "1", "--held-out-trials", "1", "--threads", "2",
                           "--generations", "100000", "--out", stopped.string()},
                          log);
  ASSERT_GE(pid, 0);
  // Interrupt once at least one generation is on disk.
  EXPECT_EQ(
      signal_when(
          pid, SIGINT, std::chrono::seconds(60),
          [&] { return fs::exists(stopped / "generations.csv") && count_lines(stopped / "generations.csv") >= 2; }),
      130);
  const std::string output = slurp(log);
  EXPECT_NE(output.find(" generations are checkpointed in "), std::string::npos) << output;
  EXPECT_NE(output.find("swarmtune evolve --out " + stopped.string() + " --resume"), std::string::npos) << output;

  // Finish it one generation later, and compare with a straight run of that length.
  const long done = count_lines(stopped / "generations.csv") - 1;
  const std::string generations = std::to_string(done + 1);
  const Result resumed =
      run("evolve --resume --threads 1 --generations " + generations + " --out '" + stopped.string() + "'");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  const fs::path straight = dir_ / "straight";
  const Result whole = run("evolve " + kTiny + "--generations " + generations + " --out '" + straight.string() + "'");
  ASSERT_EQ(whole.status, 0) << whole.output;
  for (const char* f : {"evaluations.jsonl", "best.json", "config.toml"})
    EXPECT_EQ(slurp(stopped / f), slurp(straight / f)) << f;
  EXPECT_EQ(without_wall(slurp(stopped / "generations.csv")), without_wall(slurp(straight / "generations.csv")));
}

TEST_F(EvolveCli, ProgressNumbersGenerationsFromZeroLikeTheCsvAndShowsBestSoFar) {
  const Result r = run("evolve " + kTiny + "--generations 2 --out '" + (dir_ / "p").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("generation 0 running"), std::string::npos) << "a line before the first generation ends\n"
                                                                      << r.output;
  EXPECT_NE(r.output.find("generation 0 done (1/2): best so far "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("generation 1 done (2/2): best so far "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("generation 2 done"), std::string::npos) << "generations.csv has rows 0 and 1 only";
  EXPECT_NE(r.output.find("held-out stage: 4/4 genotypes"), std::string::npos) << r.output;
}

TEST_F(EvolveCli, ResumingAFinishedRunSaysItIsCompleteAndRedoesNothing) {
  const fs::path d = dir_ / "done";
  ASSERT_EQ(run("evolve " + kTiny + "--generations 1 --out '" + d.string() + "'").status, 0);
  const std::string best = slurp(d / "best.json"), jsonl = slurp(d / "evaluations.jsonl");
  const Result r = run("evolve --resume --out '" + d.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(d.string() + ": the run is complete (1 generations, best.json written)"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("held-out stage"), std::string::npos) << "no held-out re-evaluation\n" << r.output;
  EXPECT_EQ(slurp(d / "best.json"), best);
  EXPECT_EQ(slurp(d / "evaluations.jsonl"), jsonl);
}

TEST_F(EvolveCli, CtrlCDuringTheHeldOutStageStopsItAndResumeFinishesIt) {
  const fs::path d = dir_ / "held";
  const std::string log = (dir_ / "held.log").string();
  // 4 finalists × 2 × 200 held-out trials, evaluated as one batch: the signal lands inside it, the
  // batch finishes, and the stop is honoured before anything of the answer is written.
  const pid_t pid = spawn({"evolve", "--population", "4", "--trials", "1", "--held-out-trials", "200", "--threads", "2",
                           "--generations", "1", "--out", d.string()},
                          log);
  ASSERT_GE(pid, 0);
  EXPECT_EQ(signal_when(pid, SIGINT, std::chrono::seconds(120),
                        [&] { return slurp(log).find("held-out stage: re-evaluating") != std::string::npos; }),
            130);
  const std::string output = slurp(log);
  EXPECT_NE(output.find("interrupted in the held-out stage"), std::string::npos) << output;
  EXPECT_NE(output.find("swarmtune evolve --out " + d.string() + " --resume"), std::string::npos) << output;
  EXPECT_NE(output.find("held-out stage: 4/4 genotypes"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(d / "best.json"));
  // The resume re-runs the held-out stage (here on fewer trials) and writes the answer.
  const Result resumed = run("evolve --resume --held-out-trials 1 --out '" + d.string() + "'");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_TRUE(fs::exists(d / "best.json"));
}

TEST_F(EvolveCli, TheConfigTomlARunWroteRepeatsTheRunAndFlagsOverrideIt) {
  const fs::path a = dir_ / "a";
  const Result first = run("evolve " + kTiny +
                           "--generations 2 --seed 7 --elite-fraction 0.25 "
                           "--parent-fraction 0.5 --mutation-probability 0.4 --reinit-probability 0.1 "
                           "--sigma-theta 0.3 --sigma-rho-gene 2 --reevaluate-top 3 --hall-of-fame 2 "
                           "--quiet --out '" +
                           a.string() + "'");
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string config = slurp(a / "config.toml");
  for (const char* line : {"elite_fraction = 0.25", "parent_fraction = 0.5", "mutation_probability = 0.4",
                           "reinit_probability = 0.1", "sigma_theta = 0.3", "sigma_rho_gene = 2.0",
                           "reevaluate_top = 3", "hall_of_fame = 2", "seed = 7", "generations = 2"})
    EXPECT_NE(config.find(line), std::string::npos) << line << "\n" << config;
  // 0.25 × 4 = 1 clone (the default 0.05 would give none): one clone line, in generation 1.
  long clones = 0;
  for (const std::string& line : swarmtune::test::lines(slurp(a / "evaluations.jsonl")))
    if (line.find("\"clone\":true") != std::string::npos) {
      ++clones;
      EXPECT_NE(line.find("\"generation\":1,\"index\":0,"), std::string::npos) << line;
    }
  EXPECT_EQ(clones, 1);

  // The file alone (no flags but --out and --threads) repeats the run byte for byte.
  const fs::path b = dir_ / "b";
  const Result again =
      run("evolve '" + (a / "config.toml").string() + "' --threads 1 --quiet --out '" + b.string() + "'");
  ASSERT_EQ(again.status, 0) << again.output;
  for (const char* f : {"evaluations.jsonl", "best.json", "config.toml"}) EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;

  // A flag given with the file wins over the file's value.
  const fs::path c = dir_ / "c";
  const Result changed = run("evolve '" + (a / "config.toml").string() +
                             "' --sigma-theta 0.05 --seed 8 "
                             "--generations 1 --quiet --out '" +
                             c.string() + "'");
  ASSERT_EQ(changed.status, 0) << changed.output;
  const std::string changed_config = slurp(c / "config.toml");
  EXPECT_NE(changed_config.find("sigma_theta = 0.05"), std::string::npos) << changed_config;
  EXPECT_NE(changed_config.find("elite_fraction = 0.25"), std::string::npos) << changed_config;
  EXPECT_NE(changed_config.find("seed = 8"), std::string::npos) << changed_config;
  EXPECT_NE(changed_config.find("generations = 1"), std::string::npos) << changed_config;

  EXPECT_NE(run("evolve --help").output.find("or a run's config.toml"), std::string::npos);

  // Other commands refuse a run's config.toml, saying where it belongs.
  const Result evaluate = run("evaluate '" + (a / "config.toml").string() + "' --theta 1 --rho 600 --trials 1");
  EXPECT_NE(evaluate.status, 0);
  EXPECT_NE(evaluate.output.find("give this file to swarmtune evolve"), std::string::npos) << evaluate.output;
}

TEST_F(EvolveCli, ABadValueInAConfigFileIsOneLineNamingFileFieldAndValue) {
  const fs::path file = dir_ / "bad.toml";
  std::ofstream(file) << "[[variants]]\nname = \"v\"\ntrials = 1\n[[variants.resources]]\nradius = 0.25\n"
                         "target = true\n[ga]\nmutation_probability = 0.95\n";
  const Result r = run("evolve '" + file.string() + "' --generations 1 --out '" + (dir_ / "x").string() + "'");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("ga.reinit_probability"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("must be <= 1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x" / "checkpoint.json"));
}

}  // namespace
