#include "ga/run.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "ga/progress.h"
#include "sim/io.h"
#include "tests/ga/fake_objective.h"
#include "tests/support/cli.h"

namespace swarmtune::ga {
namespace {

namespace fs = std::filesystem;
using swarmtune::test::without_wall;
using testing::fake_objective;

class RunDir : public swarmtune::test::TempDirTest {
 protected:
  RunDir() : TempDirTest("swarmtune_ga_") {}
};

RunSpec small_spec(const std::string& out, int generations = 8) {
  RunSpec spec;
  spec.ga.population = 16;
  spec.ga.generations = generations;
  spec.ga.held_out_trials = 50;
  spec.ga.reevaluate_top = 5;
  spec.ga.hall_of_fame = 3;
  spec.seed = 2024;
  spec.out_dir = out;
  spec.protocol_toml = "name = \"fake\"\n";
  return spec;
}

std::string slurp(const std::string& dir, const char* name) { return sim::read_file((fs::path(dir) / name).string()); }

void expect_same_run(const std::string& a, const std::string& b) {
  EXPECT_EQ(without_wall(slurp(a, "generations.csv")), without_wall(slurp(b, "generations.csv")));
  EXPECT_EQ(slurp(a, "evaluations.jsonl"), slurp(b, "evaluations.jsonl"));
  EXPECT_EQ(slurp(a, "best.json"), slurp(b, "best.json"));
  EXPECT_EQ(slurp(a, "config.toml"), slurp(b, "config.toml"));
}

RunOutcome run(const RunSpec& spec, const RunHooks& hooks = {}) {
  return run_evolution(spec, fake_objective(20, 1), fake_objective(100, 2), hooks);
}

TEST_F(RunDir, LeavesEveryFileWithOneRowPerGeneration) {
  const RunOutcome outcome = run(small_spec(dir("a")));
  EXPECT_TRUE(outcome.finished);
  EXPECT_EQ(outcome.generations_done, 8u);
  for (const char* name : {"config.toml", "generations.csv", "evaluations.jsonl", "best.json", "checkpoint.json"})
    EXPECT_TRUE(fs::exists(fs::path(dir("a")) / name)) << name;
  const std::string csv = slurp(dir("a"), "generations.csv");
  EXPECT_EQ(csv.rfind("generation,best_theta,best_rho,best_fitness,mean_fitness,std_fitness,", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 8);
  const std::string jsonl = slurp(dir("a"), "evaluations.jsonl");
  EXPECT_EQ(std::count(jsonl.begin(), jsonl.end(), '\n'), 8 * 16 + 5);  // + held-out finalists
  const std::string best = slurp(dir("a"), "best.json");
  for (const char* key : {"\"theta\"", "\"rho\"", "\"fitness\"", "\"ci\"", "\"hall_of_fame\""})
    EXPECT_NE(best.find(key), std::string::npos) << key;
  EXPECT_EQ(outcome.hall_of_fame.size(), 3u);
  const std::string config = slurp(dir("a"), "config.toml");
  EXPECT_NE(config.find("name = \"fake\""), std::string::npos);
  EXPECT_NE(config.find("[ga]\npopulation = 16\n"), std::string::npos);
  EXPECT_NE(config.find("seed = 2024"), std::string::npos);
}

TEST_F(RunDir, SameSeedGivesTheSameBytes) {
  run(small_spec(dir("a")));
  run(small_spec(dir("b")));
  expect_same_run(dir("a"), dir("b"));
  RunSpec other = small_spec(dir("c"));
  other.seed = 2025;
  run(other);
  EXPECT_NE(without_wall(slurp(dir("a"), "generations.csv")), without_wall(slurp(dir("c"), "generations.csv")));
}

TEST_F(RunDir, InterruptedAndResumedRunEqualsAnUninterruptedOne) {
  run(small_spec(dir("straight")));
  for (int stop_after : {1, 3, 7}) {
    const std::string d = dir("stopped" + std::to_string(stop_after));
    int generations = 0;
    RunHooks hooks;
    hooks.on_generation = [&](const GenerationReport&) { ++generations; };
    hooks.stop_requested = [&] { return generations >= stop_after; };
    const RunOutcome first = run(small_spec(d), hooks);
    EXPECT_FALSE(first.finished);
    EXPECT_EQ(first.generations_done, static_cast<std::uint64_t>(stop_after));
    EXPECT_FALSE(fs::exists(fs::path(d) / "best.json"));
    EXPECT_EQ(read_stored_run(d).generations_done, static_cast<std::uint64_t>(stop_after));
    RunSpec again = small_spec(d);
    again.resume = true;
    EXPECT_TRUE(run(again).finished);
    expect_same_run(dir("straight"), d);
  }
}

TEST_F(RunDir, KilledMidGenerationLosesOnlyThatGeneration) {
  run(small_spec(dir("straight")));
  const std::string d = dir("killed");
  int generations = 0;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) { ++generations; };
  hooks.stop_requested = [&] { return generations >= 4; };
  run(small_spec(d), hooks);
  // What kill -9 during generation 4 leaves: rows appended, checkpoint not yet replaced.
  std::ofstream(fs::path(d) / "evaluations.jsonl", std::ios::app) << "{\"phase\":\"train\",\"gen";
  std::ofstream(fs::path(d) / "generations.csv", std::ios::app) << "4,0.5,1000,0.1\n";
  RunSpec again = small_spec(d);
  again.resume = true;
  run(again);
  expect_same_run(dir("straight"), d);
}

TEST_F(RunDir, ResumingWithMoreGenerationsEqualsTheLongerRun) {
  run(small_spec(dir("long"), 10));
  run(small_spec(dir("short"), 6));
  RunSpec extend = small_spec(dir("short"), 10);
  extend.resume = true;
  run(extend);
  expect_same_run(dir("long"), dir("short"));
}

TEST_F(RunDir, ResumeMayChangeHowTheAnswerIsChosen) {
  RunHooks hooks;
  hooks.stop_requested = [] { return true; };
  run(small_spec(dir("a")), hooks);
  RunSpec again = small_spec(dir("a"));
  again.resume = true;
  again.ga.held_out_trials = 80;
  again.ga.reevaluate_top = 8;
  again.ga.hall_of_fame = 4;
  const RunOutcome outcome = run(again);
  ASSERT_TRUE(outcome.finished);
  EXPECT_EQ(outcome.hall_of_fame.size(), 4u);
  EXPECT_NE(slurp(dir("a"), "config.toml").find("held_out_trials = 80"), std::string::npos);
}

TEST_F(RunDir, ResumeThatDoesNotMatchTheStoredRunIsRefused) {
  RunHooks hooks;
  hooks.stop_requested = [] { return true; };
  run(small_spec(dir("a")), hooks);
  RunSpec seed = small_spec(dir("a"));
  seed.resume = true;
  seed.seed = 7;
  EXPECT_THROW(
      {
        try {
          run(seed);
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("--seed 2024"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  RunSpec population = small_spec(dir("a"));
  population.resume = true;
  population.ga.population = 20;
  EXPECT_THROW(run(population), std::runtime_error);
  RunSpec protocol = small_spec(dir("a"));
  protocol.resume = true;
  protocol.protocol_toml = "name = \"other\"\n";
  EXPECT_THROW(run(protocol), std::runtime_error);
}

TEST_F(RunDir, FreshRunIntoAnExistingRunIsRefusedAndResumeNeedsACheckpoint) {
  run(small_spec(dir("a"), 2));
  EXPECT_THROW(run(small_spec(dir("a"), 2)), std::runtime_error);
  RunSpec nothing = small_spec(dir("empty"), 2);
  nothing.resume = true;
  EXPECT_THROW(run(nothing), std::runtime_error);
}

TEST_F(RunDir, SecondProcessInARunningDirectoryIsRefused) {
  std::string refusal;
  RunHooks hooks;
  hooks.on_generation = [&](const GenerationReport&) {
    if (!refusal.empty()) return;
    RunSpec again = small_spec(dir("a"));
    again.resume = true;
    try {
      run(again);
      refusal = "accepted";
    } catch (const std::runtime_error& e) {
      refusal = e.what();
    }
  };
  run(small_spec(dir("a"), 2), hooks);
  EXPECT_NE(refusal.find("another swarmtune evolve is running in"), std::string::npos) << refusal;
}

TEST_F(RunDir, EveryGenerationIsEvaluatedOnItsOwnRoundAndHeldOutOnlyAtTheEnd) {
  std::vector<std::uint64_t> training_rounds, held_rounds;
  RunSpec spec = small_spec(dir("a"), 5);
  spec.deduplicate = false;
  run_evolution(spec, fake_objective(20, 1, &training_rounds), fake_objective(100, 2, &held_rounds));
  EXPECT_EQ(training_rounds, (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  // Held out: one call per finalist (so that Ctrl-C is heard between them), all on round 0.
  ASSERT_FALSE(held_rounds.empty());
  EXPECT_LE(held_rounds.size(), static_cast<std::size_t>(spec.ga.reevaluate_top));
  EXPECT_EQ(held_rounds, std::vector<std::uint64_t>(held_rounds.size(), 0));
}

TEST_F(RunDir, ClonesAreReEvaluatedEveryGeneration) {
  run(small_spec(dir("a"), 3));
  std::istringstream in(slurp(dir("a"), "evaluations.jsonl"));
  std::string line;
  int clone_lines = 0;
  while (std::getline(in, line))
    if (line.find("\"clone\":true") != std::string::npos) {
      ++clone_lines;
      EXPECT_NE(line.find("\"phase\":\"train\""), std::string::npos);
    }
  EXPECT_EQ(clone_lines, 2 * 1);  // 5% of 16 = 0.8 → 1 clone, in generations 1 and 2
}

TEST_F(RunDir, DeduplicationChangesOnlyTheSimulationCount) {
  RunSpec with = small_spec(dir("with"));
  RunSpec without = small_spec(dir("without"));
  without.deduplicate = false;
  const RunOutcome a = run(with);
  const RunOutcome b = run(without);
  EXPECT_LT(a.simulations, b.simulations);
  EXPECT_EQ(b.simulations, 8L * 16 * 20);
  // Everything but the simulation counts is the same.
  auto answer = [&](const std::string& d) {
    const std::string best = slurp(d, "best.json");
    return best.substr(best.find("\"hall_of_fame\""));
  };
  EXPECT_EQ(answer(dir("with")), answer(dir("without")));
  // generations.csv without its last two columns (simulations, wall_seconds).
  EXPECT_EQ(without_wall(without_wall(slurp(dir("with"), "generations.csv"))),
            without_wall(without_wall(slurp(dir("without"), "generations.csv"))));
}

TEST_F(RunDir, FindsTheFakePeakNearThetaOneRhoSixHundred) {
  RunSpec spec = small_spec(dir("a"), 40);
  spec.ga.population = 32;
  const RunOutcome outcome = run(spec);
  ASSERT_TRUE(outcome.finished);
  const fitness::Candidate best = outcome.hall_of_fame.front().candidate;
  EXPECT_GT(best.theta, 0.8);
  EXPECT_NEAR(std::log10(best.rho), std::log10(600.0), 0.7);
  // The hall of fame is ordered by the held-out re-evaluation, not by training fitness.
  for (std::size_t i = 1; i < outcome.hall_of_fame.size(); ++i)
    EXPECT_GE(outcome.hall_of_fame[i - 1].held_out.overall.fitness, outcome.hall_of_fame[i].held_out.overall.fitness);
}

// The message parse_run_config throws for `text`, or "" if it parses.
std::string run_config_error(const std::string& text) {
  try {
    parse_run_config(text, "config.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RunConfig, TheConfigTomlARunWritesReadsBackToTheSameRun) {
  RunSpec spec;
  spec.ga.population = 12;
  spec.ga.generations = 7;
  spec.ga.elite_fraction = 0.25;
  spec.ga.parent_fraction = 0.5;
  spec.ga.mutation_probability = 0.3;
  spec.ga.reinit_probability = 0.1;
  spec.ga.sigma_theta = 0.05;
  spec.ga.sigma_rho_gene = 0.7;
  spec.ga.held_out_trials = 9;
  spec.ga.reevaluate_top = 4;
  spec.ga.hall_of_fame = 2;
  spec.ga.bounds.rho_gene_max = 6.0;
  spec.seed = 18446744073709551615ULL;  // above TOML's int64: written as a string
  spec.engine = "model";
  spec.protocol_toml = fitness::protocol_to_toml(fitness::paper_protocol());
  const std::string text = config_toml(spec);
  const RunConfigFile file = parse_run_config(text, "config.toml");
  EXPECT_EQ(to_toml(file.ga), to_toml(spec.ga));
  EXPECT_EQ(file.seed, spec.seed);
  EXPECT_EQ(file.engine, "model");
  EXPECT_EQ(file.deduplicate, true);
  EXPECT_EQ(fitness::protocol_to_toml(file.protocol), spec.protocol_toml);
  // Shortest round-trip numbers in the file, the exact values read back.
  EXPECT_EQ(text.find("0.10000000000000001"), std::string::npos);
  EXPECT_NE(text.find("elite_fraction = 0.25"), std::string::npos);
  spec.seed = 42;
  EXPECT_EQ(parse_run_config(config_toml(spec), "config.toml").seed, 42u);
}

TEST(RunConfig, APlainProtocolFileHasTheDefaultGaAndNoRunSettings) {
  const RunConfigFile file = parse_run_config(std::string(fitness::paper_protocol_toml()), "paper.toml");
  EXPECT_EQ(to_toml(file.ga), to_toml(GaConfig{}));
  EXPECT_FALSE(file.seed);
  EXPECT_FALSE(file.engine);
  EXPECT_FALSE(file.deduplicate);
}

TEST(RunConfig, EveryBadRunOrGaFieldIsNamedWithItsValue) {
  const std::string protocol(fitness::paper_protocol_toml());
  const auto error = [&](const std::string& tables) { return run_config_error(protocol + "\n" + tables); };
  std::string e = error("[run]\nseed = -3\n");
  EXPECT_NE(e.find("config.toml: run.seed = -3: must be a whole number"), std::string::npos) << e;
  e = error("[run]\nseed = \"12x\"\n");
  EXPECT_NE(e.find("run.seed = '12x'"), std::string::npos) << e;
  e = error("[run]\nengine = 3\n");
  EXPECT_NE(e.find("run.engine = 3: must be a string"), std::string::npos) << e;
  e = error("[run]\nthreads = 3\n");
  EXPECT_NE(e.find("run.threads = 3: unknown key"), std::string::npos) << e;
  e = error("[run]\ndeduplicate = false\n");
  EXPECT_NE(e.find("run.deduplicate = false: disagrees with common_random_numbers = true"), std::string::npos) << e;
  e = error("[ga]\nelite_fraction = 1.5\n");
  EXPECT_NE(e.find("ga.elite_fraction = 1.5"), std::string::npos) << e;
  e = error("[ga]\npopulaton = 8\n");
  EXPECT_NE(e.find("unknown key ga.populaton"), std::string::npos) << e;
}

// evolve --objective-command: a program's run folder records its [objective] table in place of a
// protocol, and its config.toml repeats the run (the command's quotes and backslashes intact).
TEST(RunConfig, AProgramsConfigTomlReadsBackToTheSameObjectiveAndSpace) {
  RunSpec spec;
  spec.ga = parse_ga_config("[[parameters]]\nname = \"gain\"\nrange = [0.5, 5.0]\ndefault = 1.0\n", "space.toml",
                            /*program_names=*/true);
  spec.ga.population = 12;
  spec.ga.held_out_trials = 7;
  spec.engine = kProgramEngine;
  const ProgramObjective program{R"(./run "a b" --dir C:\x)", 3, 2.5};
  spec.protocol_toml = program_toml(program);
  const std::string text = config_toml(spec);
  const RunConfigFile file = parse_run_config(text, "config.toml");
  ASSERT_TRUE(file.program.has_value());
  EXPECT_EQ(file.program->command, program.command);
  EXPECT_EQ(file.program->trials, 3);
  EXPECT_EQ(file.program->timeout, 2.5);
  EXPECT_EQ(file.engine, "program");
  EXPECT_EQ(to_toml(file.ga), to_toml(spec.ga));
  ASSERT_EQ(file.ga.declared.size(), 1u);
  EXPECT_EQ(file.ga.declared[0].name, "gain");
  EXPECT_THAT(text, ::testing::HasSubstr("held_out_trials = 7               # runs of the program per finalist"));
  // The same objective read from the checkpoint's text alone.
  const ProgramObjective again = parse_program_toml(spec.protocol_toml, "checkpoint.json");
  EXPECT_EQ(again.command, program.command);
}

TEST(RunConfig, EveryBadObjectiveFieldIsNamedWithItsValue) {
  const std::string program = "[objective]\ncommand = \"x\"\n";
  const struct {
    std::string text, expected;
  } cases[] = {
      {"[objective]\ncommand = \"\"\n", "config.toml: objective.command: must be the program to run"},
      {program + "trials = 0\n", "objective.trials = 0: must be a whole number in [1, 10000]"},
      {program + "trials = 2.5\n", "objective.trials = 2.5"},
      {program + "timeout = 0.001\n", "objective.timeout = 0.001: must be a number of seconds in [0.01, 604800]"},
      {program + "timeout = nan\n", "objective.timeout = nan"},
      {program + "runs = 3\n", "objective.runs = 3: unknown key"},
      {program + "[[variants]]\nname = \"a\"\n",
       "variants = (an array): a program's run file ([objective]) holds only"},
      {program + "[run]\nengine = \"robot\"\n",
       "run.engine = 'robot': must be \"program\" in a file with an [objective] table"},
      {std::string(fitness::paper_protocol_toml()) + "\n[run]\nengine = \"program\"\n",
       "\"program\" needs an [objective] table"},
      {program + "[[parameters]]\nname = \"9lives\"\nrange = [0.0, 1.0]\ndefault = 0.5\n",
       "a program's parameter name"},
  };
  for (const auto& c : cases) EXPECT_THAT(run_config_error(c.text), ::testing::HasSubstr(c.expected)) << c.text;
}

TEST(Progress, BarAndLineShowGenerationBestRateAndEta) {
  ProgressView v;
  v.done = 25;
  v.total = 100;
  v.best_fitness = 0.4321;
  v.point = "theta 0.9800, rho 612";
  v.simulations_per_second = 1500;
  v.eta_seconds = 3725;
  v.simulations = 160000;
  v.best_so_far = 0.5;
  v.best_so_far_point = "theta 0.9000, rho 700";
  v.best_so_far_generation = 20;
  const std::string bar = progress_bar(v, 20);
  EXPECT_EQ(bar.rfind("[#####...............] generation 24 done (25/100)  best so far 0.5000 (theta 0.9000, rho 700, "
                      "generation 20)",
                      0),
            0u)
      << bar;
  EXPECT_NE(bar.find("1500 sim/s  ETA 1h02m"), std::string::npos) << bar;
  const std::string line = progress_line(v);
  EXPECT_EQ(line,
            "generation 24 done (25/100): best so far 0.5000 (theta 0.9000, rho 700, generation 20), "
            "this generation 0.4321; simulations 160000 (1500/s), eta 1h02m");
  EXPECT_EQ(format_duration(187), "3m07s");

  // Best so far keeps an earlier, higher generation's best; a later, higher one replaces it.
  BestSoFar best;
  best.offer(0.6, "theta 1, rho 600", 3);
  best.offer(0.4, "theta 0.5, rho 10", 4);
  EXPECT_EQ(best.fitness, 0.6);
  EXPECT_EQ(best.generation, 3u);
  best.offer(0.7, "theta 0.8, rho 900", 5);
  EXPECT_EQ(best.generation, 5u);
  EXPECT_EQ(best.point, "theta 0.8, rho 900");
  EXPECT_EQ(format_duration(std::nan("")), "?");
}

TEST(ProgressText, ABudgetLineSaysWhatIsSpentTheBestYetAndTheEta) {
  BudgetProgress p{12, 48, 30000, 0.41, "theta 0.6100, rho 1.2e+05", 3.0};
  EXPECT_EQ(budget_line("refine", p),
            "refine: 12 evaluations, 48/30000 simulations (0.2 %), best so far 0.4100 (theta 0.6100, rho 1.2e+05); "
            "3s, eta 31m12s");
  p.best = std::nan("");
  EXPECT_THAT(budget_line("refine", p), ::testing::HasSubstr("no valid evaluation yet"));
  p.simulations = 30000;
  EXPECT_THAT(budget_line("refine", p), ::testing::HasSubstr("30000/30000 simulations (100.0 %)"));
  EXPECT_THAT(budget_line("refine", p), ::testing::HasSubstr("eta 0s"));
  p.simulations = 0;
  EXPECT_THAT(budget_line("refine", p), ::testing::HasSubstr("eta ?"));
}

}  // namespace
}  // namespace swarmtune::ga
