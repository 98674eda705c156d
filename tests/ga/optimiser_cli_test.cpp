// End-to-end tests of `swarmtune refine`, `landscape` and `compare` (SWARMTUNE_BINARY) on the
// built-in paper protocol with the mean-field ODE engine (--engine model: milliseconds per
// evaluation), kept tiny: the files they write, the budget, bad flags as one line, the landscape
// resuming without recomputing, and the same bytes at 1 and 2 threads.

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::have_binary;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using ::testing::HasSubstr;
using ::testing::Not;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("swarmtune_optimiser_cli_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(RefineCli, RunsWithinTheBudgetAndWritesItsFiles) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path dir = scratch("refine");
  const Result r =
      run("refine --engine model --trials 2 --threads 1 --theta 0.5 --rho 1000 "
          "--algorithm LN_SBPLX --budget 42 --held-out-trials 2 --out " +
          dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("best: theta = "));
  const std::string best = slurp(dir / "best.json");
  EXPECT_THAT(best, HasSubstr("\"simulations\": 40"));  // 10 evaluations of 4 fit in 42
  EXPECT_THAT(best, HasSubstr("\"held_out\""));
  EXPECT_THAT(slurp(dir / "evaluations.csv"), HasSubstr("index,phase,round,theta,log10_rho"));
  // Progress: at least the closing line, with the budget spent and the best yet; --quiet, none.
  EXPECT_THAT(r.output, HasSubstr("refine: 10 evaluations, 40/42 simulations (95.2 %), best so far "));
  const Result quiet =
      run("refine --engine model --trials 2 --threads 1 --theta 0.5 --rho 1000 "
          "--algorithm LN_SBPLX --budget 42 --held-out-trials 2 --quiet --replace --out " +
          dir.string());
  ASSERT_EQ(quiet.status, 0) << quiet.output;
  EXPECT_THAT(quiet.output, Not(HasSubstr("refine: 10 evaluations")));
  EXPECT_THAT(quiet.output, HasSubstr("best: theta = "));
}

// The paper's protocol with 300 s trials, in a scratch folder: the robot engine, cheaply, so that
// every answer an optimiser gets differs (the model engine's are often equal).
fs::path short_protocol(const std::string& folder) {
  const fs::path path = scratch(folder) / "short.toml";
  std::string text = slurp(fs::path(SWARMTUNE_SOURCE_DIR) / "experiments/protocols/paper.toml");
  const std::size_t at = text.find("duration = 3600.0");
  if (at == std::string::npos) ADD_FAILURE() << "paper.toml has no duration = 3600.0";
  else text.replace(at, 17, "duration = 300.0 ");
  std::ofstream(path) << text;
  return path;
}

// best.json without its "wall_s" line (dump(2) puts each key on its own line).
std::string without_wall(const std::string& json) {
  std::istringstream in(json);
  std::string out;
  for (std::string line; std::getline(in, line);)
    if (line.find("\"wall_s\"") == std::string::npos) out += line + "\n";
  return out;
}

// A refine run stopped part-way (here: its journal cut to its first calls and half a line, as a
// kill -9 leaves it) resumes with --resume to the files of a run that never stopped, for every
// kind of optimiser: the journal's answers take it back along the same path unsimulated.
TEST(RefineCli, AStoppedRunResumesToTheBytesOfARunThatNeverStopped) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const bool optuna = std::system("/usr/bin/python3 -c 'import optuna' >/dev/null 2>&1") == 0;
  const fs::path protocol = short_protocol("resume_protocol");
  for (const std::string algorithm : {"LN_SBPLX", "ga", "cmaes", "ga+LN_BOBYQA", "optuna-tpe"}) {
    if (algorithm == "optuna-tpe" && !optuna) continue;
    const std::string flags = "refine '" + protocol.string() +
                              "' --trials 1 --threads 2 --theta 0.5 --rho 1000 --algorithm " + algorithm +
                              " --budget 60 --held-out-trials 2 --quiet --ga-population 4 --out ";
    const fs::path straight = scratch("resume_straight"), stopped = scratch("resume_stopped");
    const Result a = run(flags + straight.string());
    ASSERT_EQ(a.status, 0) << algorithm << ": " << a.output;
    const Result b = run(flags + stopped.string());
    ASSERT_EQ(b.status, 0) << algorithm << ": " << b.output;
    // Keep the first third of the calls and half of the next line; drop the answer files.
    const std::string journal = slurp(stopped / "journal.jsonl");
    std::size_t cut = 0;
    const long lines = std::count(journal.begin(), journal.end(), '\n');
    ASSERT_GE(lines, 3) << algorithm;
    for (long k = 0; k < lines / 3; ++k) cut = journal.find('\n', cut) + 1;
    std::ofstream(stopped / "journal.jsonl", std::ios::trunc) << journal.substr(0, cut + 20);
    for (const char* f : {"best.json", "evaluations.csv", "protocol.toml"}) fs::remove(stopped / f);
    const Result resumed = run(flags + stopped.string() + " --resume");
    ASSERT_EQ(resumed.status, 0) << algorithm << ": " << resumed.output;
    EXPECT_THAT(resumed.output, HasSubstr(std::to_string(lines / 3) + " evaluation calls to replay (a last line cut "
                                                                      "short is run again)"))
        << algorithm;
    EXPECT_EQ(slurp(stopped / "evaluations.csv"), slurp(straight / "evaluations.csv")) << algorithm;
    EXPECT_EQ(slurp(stopped / "journal.jsonl"), slurp(straight / "journal.jsonl")) << algorithm;
    EXPECT_EQ(without_wall(slurp(stopped / "best.json")), without_wall(slurp(straight / "best.json"))) << algorithm;
  }
}

TEST(RefineCli, AResumeWithOtherSettingsOrADamagedJournalIsRefusedNamingWhy) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path dir = scratch("resume_refused");
  const std::string flags =
      "refine --engine model --trials 2 --threads 1 --theta 0.5 --rho 1000 --algorithm LN_SBPLX --held-out-trials 2 "
      "--quiet --out " +
      dir.string();
  ASSERT_EQ(run(flags + " --budget 40").status, 0);
  const Result other = run(flags + " --budget 80 --resume");
  EXPECT_EQ(other.status, 2);
  EXPECT_THAT(other.output, HasSubstr("was run with other settings (budget: 40 in the run, 80 now)"));
  std::string journal = slurp(dir / "journal.jsonl");
  journal[journal.find("\"round\"") + 2] = 'X';  // damage the first line
  std::ofstream(dir / "journal.jsonl", std::ios::trunc) << journal;
  const Result damaged = run(flags + " --budget 40 --resume");
  EXPECT_EQ(damaged.status, 2);
  EXPECT_THAT(damaged.output, HasSubstr("journal.jsonl: line 1 is damaged"));
  const Result fresh = run(flags + " --budget 40");  // a fresh run over it needs --replace
  EXPECT_EQ(fresh.status, 2);
  EXPECT_THAT(fresh.output, HasSubstr("--replace"));
  const Result nothing =
      run("refine --engine model --trials 2 --theta 0.5 --rho 1000 --algorithm LN_SBPLX --budget 40 "
          "--resume --out " +
          scratch("resume_nothing").string());
  EXPECT_EQ(nothing.status, 2);
  EXPECT_THAT(nothing.output, HasSubstr("holds no refine run to resume"));
}

// Any program as the objective: refine and compare drive experiments/objective/example.py (a
// seeded hill with its top at theta 0.6, rho 1e4, gain 2.5) through --objective-command, each of
// its space's parameters (theta, rho and gain, declared in its space.toml) passed by its own name.
TEST(ObjectiveCommandCli, RefineAndCompareTuneAProgramsParametersByName) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const std::string program = std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/objective/example.py";
  const std::string space = std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/objective/space.toml";
  const std::string flags = "--objective-command '" + program + "' --space '" + space + "' ";
  const fs::path dir = scratch("objective_refine");
  const Result r = run("refine " + flags +
                       "--algorithm LN_SBPLX --budget 150 --held-out-trials 5 --threads 2 "
                       "--quiet --out " +
                       dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("objective: the program '" + program + "'"));
  EXPECT_THAT(r.output, HasSubstr("over 5 runs"));
  const std::string best = slurp(dir / "best.json");
  EXPECT_THAT(best, HasSubstr("\"engine\": \"program\""));
  EXPECT_THAT(best, HasSubstr("\"gain\": "));
  EXPECT_THAT(slurp(dir / "evaluations.csv"), HasSubstr("index,phase,round,theta,rho,gain,fitness"));
  EXPECT_FALSE(fs::exists(dir / "protocol.toml"));
  // The answer is near the hill's top (training fitness close to its height 1, noise sd 0.02).
  const std::size_t at = r.output.find("training fitness ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_GT(std::stod(r.output.substr(at + 17)), 0.9) << r.output;

  const fs::path cmp = scratch("objective_compare");
  const Result c = run("compare " + flags +
                       "--optimisers LN_SBPLX,cmaes --budget 30 --repeats 2 --held-out-trials 3 --checkpoints 1 "
                       "--threads 2 --out " +
                       cmp.string());
  ASSERT_EQ(c.status, 0) << c.output;
  EXPECT_THAT(slurp(cmp / "compare.json"), HasSubstr("\"engine\": \"program\""));
  EXPECT_THAT(c.output, HasSubstr("held-out simulations"));
}

// evolve --objective-command: the GA on a program, its run folder resumable to the same bytes, its
// config.toml repeating the run, and a resume that changes the objective refused.
TEST(ObjectiveCommandCli, EvolveTunesAProgramAndAStoppedRunResumesToTheSameBytes) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const std::string program = std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/objective/example.py";
  const std::string space = std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/objective/space.toml";
  const std::string flags = "evolve --objective-command '" + program + "' --space '" + space +
                            "' --population 12 --held-out-trials 3 --reevaluate-top 3 --hall-of-fame 2 --quiet ";
  const fs::path dir = scratch("objective_evolve");
  const Result whole = run(flags + "--generations 5 --threads 2 --out " + (dir / "whole").string());
  ASSERT_EQ(whole.status, 0) << whole.output;
  EXPECT_THAT(whole.output, HasSubstr("over 3 runs"));
  EXPECT_THAT(whole.output, HasSubstr("training runs of the program"));
  const std::string best = slurp(dir / "whole" / "best.json");
  EXPECT_THAT(best, HasSubstr("\"engine\": \"program\""));
  EXPECT_THAT(best, HasSubstr("\"gain\": "));
  EXPECT_THAT(best, Not(HasSubstr("\"n\": ")));  // no simulator counts for a program
  const std::string config = slurp(dir / "whole" / "config.toml");
  EXPECT_THAT(config, HasSubstr("[objective]"));
  EXPECT_THAT(config, HasSubstr("engine = \"program\""));
  // The GA climbs the hill: its answer's held-out fitness is above generation 0's mean.
  std::istringstream csv(slurp(dir / "whole" / "generations.csv"));
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  const auto fields = [](const std::string& line) {
    std::vector<std::string> out;
    std::istringstream in(line);
    for (std::string f; std::getline(in, f, ',');) out.push_back(f);
    return out;
  };
  const std::vector<std::string> names = fields(header), values = fields(first);
  const auto mean_at = std::find(names.begin(), names.end(), "mean_fitness");
  ASSERT_NE(mean_at, names.end()) << header;
  const double first_mean = std::stod(values.at(static_cast<std::size_t>(mean_at - names.begin())));
  const double answer = std::stod(best.substr(best.find("\"fitness\": ") + 11));
  EXPECT_GT(answer, first_mean + 0.1) << best;

  const fs::path part = dir / "part";
  ASSERT_EQ(run(flags + "--generations 2 --out " + part.string()).status, 0);
  const Result resumed = run("evolve --out " + part.string() + " --resume --generations 5 --threads 1 --quiet");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(slurp(part / "evaluations.jsonl"), slurp(dir / "whole" / "evaluations.jsonl"));
  EXPECT_EQ(slurp(part / "best.json"), best);
  const Result again =
      run("evolve '" + (dir / "whole" / "config.toml").string() + "' --quiet --out " + (dir / "again").string());
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(slurp(dir / "again" / "evaluations.jsonl"), slurp(dir / "whole" / "evaluations.jsonl"));

  const Result other = run("evolve --out " + part.string() + " --resume --generations 6 --objective-command '" +
                           program + "' --objective-trials 2");
  EXPECT_EQ(other.status, 2) << other.output;
  EXPECT_THAT(other.output,
              HasSubstr("was run with another objective (trials 1 in the run, 2 now (--objective-trials))"));
  EXPECT_THAT(other.output, Not(HasSubstr("[objective]"))) << "one line, not the stored table";
  const Result trials = run("evolve --out " + part.string() + " --resume --trials 3");
  EXPECT_EQ(trials.status, 2) << trials.output;
  EXPECT_THAT(trials.output, HasSubstr("is a program's run (--objective-command)"));
  const Result simulator = run("evolve --out " + (dir / "whole").string() + " --resume --engine model");
  EXPECT_EQ(simulator.status, 2) << simulator.output;
}

TEST(ObjectiveCommandCli, WhatCannotGoWithAProgramIsRefusedNamingIt) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const std::string base = "refine --algorithm LN_SBPLX --budget 10 ";
  const Result with_protocol = run(base + "'" + std::string(SWARMTUNE_SOURCE_DIR) +
                                   "/experiments/protocols/paper.toml' --objective-command true");
  EXPECT_EQ(with_protocol.status, 2);
  EXPECT_THAT(with_protocol.output, HasSubstr("and --objective-command: the program is the objective"));
  const Result space_alone = run(base + "--space x.toml");
  EXPECT_EQ(space_alone.status, 2);
  EXPECT_THAT(space_alone.output, HasSubstr("--space needs --objective-command"));
  const Result zero = run(base + "--objective-command true --objective-trials 0");
  EXPECT_THAT(zero.output, HasSubstr("--objective-trials = 0: must be in [1, 10000]"));
  const fs::path dir = scratch("objective_refused");
  std::ofstream(dir / "one.toml") << "[[parameters]]\nname = \"x\"\nrange = [0.0, 1.0]\n";
  std::ofstream(dir / "bad.toml") << "[[parameters]]\nname = \"9lives\"\nrange = [0.0, 1.0]\ndefault = 0.5\n";
  const Result bad_name = run(base + "--objective-command true --space '" + (dir / "bad.toml").string() + "'");
  EXPECT_EQ(bad_name.status, 2);
  EXPECT_THAT(bad_name.output, HasSubstr("a program's parameter name"));
  // A program that fails makes its evaluations invalid, naming why; nothing crashes.
  const Result failing =
      run("refine --algorithm LN_SBPLX --budget 5 --objective-command 'echo no >&2; exit 5' "
          "--held-out-trials 0 --space '" +
          (dir / "one.toml").string() + "'");
  EXPECT_EQ(failing.status, 2) << failing.output;
  EXPECT_THAT(failing.output, HasSubstr("no valid evaluation within the budget (the first: run 1 of 1 (seed "));
  EXPECT_THAT(failing.output, HasSubstr("exit status 5; stderr: no"));
}

TEST(RefineCli, UnknownAlgorithmListsTheValidOnes) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const Result r = run("refine --engine model --theta 0.5 --rho 10 --algorithm LN_FOO --budget 100");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("unknown optimiser \"LN_FOO\""));
  EXPECT_THAT(r.output, HasSubstr("LN_BOBYQA"));
  EXPECT_THAT(r.output, HasSubstr("ga+GN_ISRES"));
}

TEST(RefineCli, StartsFromAGaRunsBestJson) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path dir = scratch("refine_from");
  std::ofstream(dir / "best.json") << R"({"theta": 0.9, "rho": 600.0, "fitness": 0.3})";
  const Result r = run("refine --engine model --trials 1 --threads 1 --from " + (dir / "best.json").string() +
                       " --algorithm LN_NELDERMEAD --budget 10 --held-out-trials 0 --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("from theta = 0.9, rho = 600"));
  // The first evaluation is the start point.
  EXPECT_THAT(slurp(dir / "out" / "evaluations.csv"), HasSubstr("\n0,LN_NELDERMEAD,0,0.9,"));
}

TEST(LandscapeCli, ResumesWithoutRecomputingAndMatchesOneRun) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path dir = scratch("landscape");
  const std::string common = "landscape --engine model --trials 1 --threads 2 --batch 2 ";
  // Whole grid at once, then the same grid in two sessions (the first cut to 3 points by
  // keeping 3 rows of the file, as a kill after a batch would).
  ASSERT_EQ(run(common + "--theta 0:1:3 --log-rho 0:9:2 --out " + (dir / "a.csv").string()).status, 0);
  const std::string whole = slurp(dir / "a.csv");
  fs::copy(dir / "a.csv.meta.json", dir / "b.csv.meta.json");
  {
    std::istringstream in(whole);
    std::string line, kept;
    for (int k = 0; k < 4 && std::getline(in, line); ++k) kept += line + "\n";
    std::ofstream(dir / "b.csv") << kept;
  }
  const Result resumed = run(common + "--theta 0:1:3 --log-rho 0:9:2 --out " + (dir / "b.csv").string());
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_THAT(resumed.output, HasSubstr("3 of 6 points to evaluate"));
  EXPECT_EQ(slurp(dir / "b.csv"), whole);
  // A different grid on the same file is refused.
  const Result other = run(common + "--theta 0:1:4 --log-rho 0:9:2 --out " + (dir / "b.csv").string());
  EXPECT_EQ(other.status, 2);
  EXPECT_THAT(other.output, HasSubstr("another protocol, seed, engine or grid"));
}

TEST(LandscapeCli, BadAxisIsOneLineNamingTheFlag) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const Result r = run("landscape --engine model --theta 0:1 --out /tmp/never.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--theta = \"0:1\""));
}

// Runs `compare` with `args` on 1 and on 2 threads into dir/one and dir/two, expects the same
// files from both, and returns the one-thread run.
Result compare_on_one_and_two_threads(const std::string& args, const fs::path& dir) {
  const Result one = run("compare " + args + "--threads 1 --out " + (dir / "one").string());
  EXPECT_EQ(one.status, 0) << one.output;
  const Result two = run("compare " + args + "--threads 2 --out " + (dir / "two").string());
  EXPECT_EQ(two.status, 0) << two.output;
  for (const char* file : {"runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv"})
    EXPECT_EQ(slurp(dir / "one" / file), slurp(dir / "two" / file)) << file;
  return one;
}

// A stopped comparison (each run's journal cut to its first calls and half a line) resumes with
// --resume to the files of one that never stopped.
TEST(CompareCli, AStoppedComparisonResumesToTheBytesOfOneThatNeverStopped) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path protocol = short_protocol("compare_resume_protocol");
  const std::string flags = "compare '" + protocol.string() +
                            "' --trials 1 --threads 2 --optimisers ga,LN_SBPLX,cmaes --budget 40 --repeats 2 "
                            "--ga-population 4 --held-out-trials 2 --checkpoints 2 --out ";
  const fs::path straight = scratch("compare_straight"), stopped = scratch("compare_stopped");
  ASSERT_EQ(run(flags + straight.string()).status, 0);
  ASSERT_EQ(run(flags + stopped.string()).status, 0);
  int cut_runs = 0;
  for (const auto& entry : fs::directory_iterator(stopped / "journals")) {
    const std::string journal = slurp(entry.path());
    const long lines = std::count(journal.begin(), journal.end(), '\n');
    std::size_t cut = 0;
    for (long k = 0; k < lines / 2; ++k) cut = journal.find('\n', cut) + 1;
    std::ofstream(entry.path(), std::ios::trunc) << journal.substr(0, cut + 10);
    ++cut_runs;
  }
  EXPECT_EQ(cut_runs, 6);  // 3 optimisers × 2 repeats
  for (const char* f : {"compare.json", "runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv"})
    fs::remove(stopped / f);
  const Result resumed = run(flags + stopped.string() + " --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  for (const char* f : {"runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv", "table.txt"})
    EXPECT_EQ(slurp(stopped / f), slurp(straight / f)) << f;
  for (const auto& entry : fs::directory_iterator(straight / "journals"))
    EXPECT_EQ(slurp(stopped / "journals" / entry.path().filename()), slurp(entry.path())) << entry.path();
  std::string other_flags = flags;
  other_flags.replace(other_flags.find("--budget 40"), 11, "--budget 80");
  const Result other = run(other_flags + stopped.string() + " --resume");
  EXPECT_EQ(other.status, 2);
  EXPECT_THAT(other.output, HasSubstr("other settings (budget: 40 in the run, 80 now)"));
}

TEST(CompareCli, SameBytesOnOneAndTwoThreads) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path dir = scratch("compare");
  const Result one = compare_on_one_and_two_threads(
      "--engine model --trials 1 --optimisers ga,LN_BOBYQA,ga+LN_SBPLX --budget 40 --repeats 3 "
      "--held-out-trials 1 --ga-population 4 ",
      dir);
  ASSERT_EQ(one.status, 0);
  EXPECT_THAT(slurp(dir / "one" / "tests.csv"), HasSubstr("ga,LN_BOBYQA,"));
  EXPECT_THAT(one.output, HasSubstr("paired Wilcoxon signed-rank tests, Holm-corrected"));
}

TEST(CompareCli, PagmoCmaesAndXnesRunSideBySideWithinTheBudgetAndRepeatOnAnyThreadCount) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path dir = scratch("compare_pagmo");
  const Result one = compare_on_one_and_two_threads(
      "--engine model --trials 1 --optimisers cmaes,xnes,LN_SBPLX --budget 42 --repeats 2 "
      "--held-out-trials 1 ",
      dir);
  ASSERT_EQ(one.status, 0);
  // Logged like the others: one row per evaluation under its own phase; 21 evaluations of 2
  // simulations (2 variants × 1 trial) fit in 42.
  const std::string log = slurp(dir / "one" / "evaluations.csv");
  for (const char* name : {"cmaes", "xnes"}) {
    long rows = 0;
    std::string last;
    for (const std::string& line : swarmtune::test::lines(log))
      if (line.starts_with(std::string(name) + ",0,")) {
        ++rows;
        last = line;
        EXPECT_THAT(line, HasSubstr(std::string(",") + name + ","));
      }
    EXPECT_EQ(rows, 21) << name;
    EXPECT_TRUE(last.ends_with(",2,42")) << last;
  }
}

TEST(RefineCli, CmaesFromAPointWritesItsAnswerAndStopsAtTheBudget) {
  if (!have_binary()) GTEST_SKIP() << "swarmtune not built";
  const fs::path dir = scratch("refine_cmaes");
  const Result r =
      run("refine --engine model --trials 2 --threads 1 --theta 0.5 --rho 1000 "
          "--algorithm cmaes --es-population 5 --budget 42 --held-out-trials 0 --out " +
          dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string best = slurp(dir / "best.json");
  EXPECT_THAT(best, HasSubstr("\"simulations\": 40"));
  EXPECT_THAT(best, HasSubstr("cmaes run 1: budget spent after 10 evaluations"));
  // The first evaluation is the start point.
  EXPECT_THAT(slurp(dir / "evaluations.csv"), HasSubstr("\n0,cmaes,0,0.5,3,1000,"));
  const Result bad = run("refine --engine model --theta 0.5 --rho 10 --algorithm xnes --es-sigma0 0 --budget 100");
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("es_sigma0 = 0"));
}

}  // namespace
