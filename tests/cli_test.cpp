// End-to-end tests of the `swarmtune` binary (SWARMTUNE_BINARY): simulate's files, bad flags
// reported as one line naming the flag, a missing scenario file, calibrate's table. Each test
// writes into its own temporary directory. Runs are short (--duration 200 s or less).

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/cli.h"

namespace {

using swarmtune::test::lines;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

class Cli : public swarmtune::test::TempDirTest {
 protected:
  Cli() : TempDirTest("swarmtune_cli_") {}
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
};

const std::string kFig4ab = std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/scenarios/fig4ab.toml";

TEST_F(Cli, SimulateWritesTracePosesSvgAndHtml) {
  const Result r =
      run("simulate '" + kFig4ab + "' --duration 200 --seed 3 --out '" + path("trace.csv") + "' --poses '" +
          path("poses.csv") + "' --svg '" + path("run.svg") + "' --html '" + path("run.html") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote"));

  const std::vector<std::string> trace = lines(slurp(path("trace.csv")));
  ASSERT_EQ(trace.size(), 1u + 201u) << "header + t = 0..200 s at 1 s";
  EXPECT_EQ(trace[0], "t,outside,r0,r1");
  EXPECT_EQ(trace[1], "0,10,0,0") << "the robots start outside the resources";
  EXPECT_THAT(trace.back(), StartsWith("200,"));

  const std::vector<std::string> poses = lines(slurp(path("poses.csv")));
  ASSERT_FALSE(poses.empty());
  EXPECT_EQ(poses[0], "t,robot,x,y,heading,state");
  EXPECT_EQ(poses.size(), 1u + 201u * 10u) << "10 robots at every second";

  const std::string svg = slurp(path("run.svg"));
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr("</svg>"));
  const std::string html = slurp(path("run.html"));
  EXPECT_THAT(html, HasSubstr("<html"));
  EXPECT_THAT(html, HasSubstr("</html>"));
  EXPECT_THAT(html, ::testing::Not(HasSubstr("src=\"http"))) << "self-contained: no external resources";
}

TEST_F(Cli, SimulateIsReproducibleAndSeedDependent) {
  for (const char* name : {"a.csv", "b.csv"})
    ASSERT_EQ(run("simulate --duration 100 --seed 9 --out '" + path(name) + "'").status, 0);
  ASSERT_EQ(run("simulate --duration 100 --seed 10 --out '" + path("c.csv") + "'").status, 0);
  EXPECT_EQ(slurp(path("a.csv")), slurp(path("b.csv")));
  EXPECT_NE(slurp(path("a.csv")), slurp(path("c.csv")));
}

// A bad value: non-zero exit, one line of output that names the flag and the value, no file.
void expect_one_line_error(const Result& r, const std::string& flag, const std::string& value) {
  EXPECT_NE(r.status, 0) << r.output;
  const std::vector<std::string> out = lines(r.output);
  ASSERT_EQ(out.size(), 1u) << r.output;
  EXPECT_THAT(out[0], HasSubstr(flag));
  EXPECT_THAT(out[0], HasSubstr(value));
}

// The built-in scenario runs the calibrated readings (sim::kDefaultReadings); --readings present
// gives the simulator before the calibration.
TEST_F(Cli, SimulateReadingsCalibratedIsTheDefaultAndAnUnknownNameIsRefused) {
  ASSERT_EQ(run("simulate --duration 100 --seed 9 --out '" + path("a.csv") + "'").status, 0);
  ASSERT_EQ(run("simulate --duration 100 --seed 9 --readings present --out '" + path("p.csv") + "'").status, 0);
  ASSERT_EQ(run("simulate --duration 100 --seed 9 --readings calibrated --out '" + path("c.csv") + "'").status, 0);
  EXPECT_EQ(slurp(path("a.csv")), slurp(path("c.csv")));
  EXPECT_NE(slurp(path("a.csv")), slurp(path("p.csv")));
  const Result r = run("simulate --duration 10 --readings fitted --out '" + path("t.csv") + "'");
  expect_one_line_error(r, "--readings", "fitted");
  EXPECT_THAT(r.output, HasSubstr("\"present\", \"calibrated\""));
  EXPECT_FALSE(std::filesystem::exists(path("t.csv")));
}

TEST_F(Cli, ThetaAboveOneIsRejectedInOneLine) {
  const Result r = run("simulate --duration 10 --theta 2 --out '" + path("t.csv") + "'");
  expect_one_line_error(r, "--theta", "2");
  EXPECT_THAT(r.output, HasSubstr("[0, 1]"));
  EXPECT_FALSE(std::filesystem::exists(path("t.csv")));
}

TEST_F(Cli, ThetaNanIsRejectedInOneLine) {
  const Result r = run("simulate --duration 10 --theta nan --out '" + path("t.csv") + "'");
  expect_one_line_error(r, "--theta", "nan");
  EXPECT_FALSE(std::filesystem::exists(path("t.csv")));
}

TEST_F(Cli, NegativeRhoIsRejectedInOneLine) {
  const Result r = run("simulate --duration 10 --rho -1 --out '" + path("t.csv") + "'");
  expect_one_line_error(r, "--rho", "-1");
  EXPECT_FALSE(std::filesystem::exists(path("t.csv")));
}

TEST_F(Cli, TooManyRobotsIsRejectedInOneLine) {
  const Result r = run("simulate --duration 10 --robots 100000 --out '" + path("t.csv") + "'");
  expect_one_line_error(r, "robots", "100000");
}

TEST_F(Cli, MissingScenarioFileIsRejectedNamingThePath) {
  const std::string missing = path("no_such_scenario.toml");
  const Result r = run("simulate '" + missing + "' --duration 10 --out '" + path("t.csv") + "'");
  EXPECT_NE(r.status, 0);
  const std::vector<std::string> out = lines(r.output);
  ASSERT_EQ(out.size(), 1u) << r.output;
  EXPECT_THAT(out[0], HasSubstr(missing));
  EXPECT_FALSE(std::filesystem::exists(path("t.csv")));
}

TEST_F(Cli, BadScenarioFileIsRejectedNamingTheField) {
  const std::string file = path("bad.toml");
  std::ofstream(file) << "robots = 10\n[[resources]]\nradius = -0.2\n";
  const Result r = run("simulate '" + file + "' --duration 10 --out '" + path("t.csv") + "'");
  EXPECT_NE(r.status, 0);
  const std::vector<std::string> out = lines(r.output);
  ASSERT_EQ(out.size(), 1u) << r.output;
  EXPECT_THAT(out[0], HasSubstr("resources[0].radius = -0.2"));
  EXPECT_THAT(out[0], HasSubstr(file));
}

struct CalibrationLine {
  int k = 0;
  double density = 0.0;
};

// Rows of the printed table for resource `resource`: "k robots/m² events sd D Q(D)".
std::vector<CalibrationLine> calibration_rows(const std::string& output, int resource) {
  std::vector<CalibrationLine> rows;
  bool in_block = false;
  for (const std::string& line : lines(output)) {
    if (line.rfind("resource r", 0) == 0) {
      in_block = line.rfind("resource r" + std::to_string(resource) + " ", 0) == 0;
      continue;
    }
    if (!in_block) continue;
    std::istringstream in(line);
    CalibrationLine row;
    double per_m2 = 0, events = 0, sd = 0, q = 0;
    if (in >> row.k >> per_m2 >> events >> sd >> row.density >> q) rows.push_back(row);
  }
  return rows;
}

TEST_F(Cli, CalibrateShowsDRisingWithTheRobotsOnTheTarget) {
  const Result r = run("calibrate '" + kFig4ab + "' --windows 6 --runs 2 --out '" + path("cal.csv") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("resource r0 (radius 0.25 m, target)"));
  const std::vector<CalibrationLine> target = calibration_rows(r.output, 0);
  ASSERT_EQ(target.size(), 10u) << r.output;  // k = 1..10 robots fit on the 0.25 m target
  EXPECT_EQ(target.front().k, 1);
  EXPECT_EQ(target.front().density, 0.0) << "a robot alone meets nobody";
  EXPECT_EQ(target.back().k, 10);
  // D saturates near the top (k = 7..10 are all crowded), so allow the noise of 12 windows there.
  for (const CalibrationLine& row : target)
    EXPECT_LE(row.density, target.back().density + 0.1) << "k = 10 crowds the target most; k = " << row.k;
  EXPECT_GT(target.back().density, 0.5) << "D approaches 1 when the group crowds the target";
  EXPECT_LT(target[1].density, target.back().density / 2) << "two robots are far from crowded";
  // The same numbers are written as CSV.
  const std::vector<std::string> csv = lines(slurp(path("cal.csv")));
  ASSERT_FALSE(csv.empty());
  EXPECT_THAT(csv[0], StartsWith("resource,radius,robots,"));
  EXPECT_EQ(csv.size(), 1u + target.size() + calibration_rows(r.output, 1).size());
}

TEST_F(Cli, BadPosePeriodIsRejectedInOneLine) {
  const Result r = run("simulate --duration 10 --pose-period 0 --poses '" + path("p.csv") + "'");
  expect_one_line_error(r, "--pose-period", "0");
  EXPECT_FALSE(std::filesystem::exists(path("p.csv")));
}

TEST_F(Cli, CalibrateRejectsAMissingScenarioNamingThePath) {
  const std::string missing = path("absent.toml");
  const Result r = run("calibrate '" + missing + "'");
  EXPECT_NE(r.status, 0);
  const std::vector<std::string> out = lines(r.output);
  ASSERT_EQ(out.size(), 1u) << r.output;
  EXPECT_THAT(out[0], HasSubstr(missing));
}

TEST_F(Cli, ParametersChecksAndUpdatesTheGeneratedSettingsTables) {
  // What CI runs on docs/parameters.md: --check fails on a stale copy, naming it and the fix;
  // --update rewrites only the text between the markers; then --check passes.
  const std::string doc = path("doc.md");
  std::ofstream(doc) << "# Head\n\n<!-- generated: scenario settings (swarmtune parameters --markdown) -->\nold\n"
                        "<!-- end generated -->\ntail\n";
  const Result stale = run("parameters --check '" + doc + "'");
  EXPECT_EQ(stale.status, 2);
  EXPECT_THAT(stale.output, AllOf(HasSubstr("--check " + doc), HasSubstr("swarmtune parameters --update")));
  ASSERT_EQ(run("parameters --update '" + doc + "'").status, 0);
  const std::string text = slurp(doc);
  EXPECT_THAT(text, AllOf(StartsWith("# Head\n"), HasSubstr("| `ir_threshold` | number |"), HasSubstr("\ntail\n")));
  EXPECT_THAT(text, ::testing::Not(HasSubstr("\nold\n")));
  EXPECT_EQ(run("parameters --check '" + doc + "'").status, 0);
  const Result printed = run("parameters --markdown");
  EXPECT_EQ(printed.status, 0);
  EXPECT_THAT(text, HasSubstr(printed.output));
  // A file without the markers, and no flag at all, are refused.
  std::ofstream(path("plain.md")) << "no markers\n";
  EXPECT_EQ(run("parameters --check '" + path("plain.md") + "'").status, 2);
  EXPECT_EQ(run("parameters").status, 2);
}

TEST_F(Cli, CapacityReportsFilledAndKeptPerRadiusBesideTheModelsS) {
  // --csv, the older spelling of --out, still works.
  const Result r = run("capacity --radii 0.15,0.3 --runs 2 --duration 600 --csv '" + path("cap.csv") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("θ = 0 (nobody decides to leave)"));
  const std::vector<std::string> csv = lines(slurp(path("cap.csv")));
  ASSERT_EQ(csv.size(), 3u);
  EXPECT_THAT(csv[1], StartsWith("0.15,10,2,"));
  EXPECT_THAT(csv[2], StartsWith("0.3,10,2,"));
  // The model takes S from that table, and refuses a radius outside it.
  const Result m = run("model fixed-points --radii 0.15,0.3 --capacity-from '" + path("cap.csv") + "'");
  EXPECT_EQ(m.status, 0) << m.output;
  const Result out = run("model fixed-points --radii 0.15,0.45 --capacity-from '" + path("cap.csv") + "'");
  EXPECT_EQ(out.status, 2);
  EXPECT_THAT(out.output, HasSubstr("radius 0.45 m is outside the measured radii [0.15, 0.3] m"));
  const Result bad = run("capacity --radii 0.2,1.5");
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("--radii 1.5: each radius must be in (0, arena_radius = 1) m"));
}

TEST_F(Cli, CalibrateRejectsZeroWindows) {
  const Result r = run("calibrate --windows 0");
  expect_one_line_error(r, "--windows", "0");
}

// evaluate --json: one JSON object with the keys, and the same bytes for the same seed at
// 1 and 2 threads once the wall-clock and thread-count fields are left out.
std::string without_run_fields(std::string json) {
  for (const char* key : {"\"threads\":", "\"wall_s\":"}) {
    const auto at = json.find(key);
    if (at == std::string::npos) continue;
    const auto end = json.find_first_of(",}", at);
    json.erase(at, end - at + (json[end] == ',' ? 1 : 0));
  }
  return json;
}

TEST_F(Cli, EvaluateJsonHasTheFitnessTermsAndCountsSimulations) {
  const Result r = run("evaluate --theta 1 --rho 600 --trials 2 --seed 5 --threads 1 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* key : {"\"fitness\":", "\"n\":", "\"s\":", "\"d\":", "\"c\":", "\"ci\":", "\"variants\":"})
    EXPECT_THAT(r.output, HasSubstr(key));
  EXPECT_THAT(r.output, HasSubstr("\"simulations\":4")) << "2 trials × 2 variants";
  const Result again = run("evaluate --theta 1 --rho 600 --trials 2 --seed 5 --threads 2 --json");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(without_run_fields(r.output), without_run_fields(again.output));
  const Result other = run("evaluate --theta 1 --rho 600 --trials 2 --seed 6 --threads 1 --json");
  EXPECT_NE(without_run_fields(r.output), without_run_fields(other.output)) << "the seed matters";
}

TEST_F(Cli, EvaluateRejectsBadGenotypesInOneLine) {
  expect_one_line_error(run("evaluate --theta 1.5 --rho 600"), "--theta", "1.5");
  expect_one_line_error(run("evaluate --theta 1 --rho -3"), "--rho", "-3");
  expect_one_line_error(run("evaluate --theta 1 --rho inf"), "--rho", "inf");
  expect_one_line_error(run("evaluate --theta 1 --rho 600 --trials 0"), "--trials", "0");
}

// The further settings of an N-dimensional space (ga/space.h), as the Python module's params take
// them: they reach every variant's scenario, are echoed in the JSON, and a bad one is named.
TEST_F(Cli, EvaluateSetReachesTheSimulationAndIsEchoed) {
  const std::string base = "evaluate --theta 1 --rho 600 --trials 2 --seed 5 --threads 1 --json";
  const Result plain = run(base);
  ASSERT_EQ(plain.status, 0) << plain.output;
  // The default decision period, set explicitly: the same numbers, the key added.
  const Result same = run(base + " --set decision_period=30");
  ASSERT_EQ(same.status, 0) << same.output;
  std::string echoed = without_run_fields(same.output);
  const std::string key = "\"decision_period\":30.0,";
  ASSERT_THAT(echoed, HasSubstr(key));
  echoed.erase(echoed.find(key), key.size());
  EXPECT_EQ(echoed, without_run_fields(plain.output));
  // Shorter runs between turns: other numbers on the same trials; two keys, comma-separated.
  const Result shorter = run(base + " --set mean_run_duration=0.5,ir_noise=0.1");
  ASSERT_EQ(shorter.status, 0) << shorter.output;
  EXPECT_THAT(shorter.output, AllOf(HasSubstr("\"mean_run_duration\":0.5"), HasSubstr("\"ir_noise\":0.1")));
  EXPECT_NE(shorter.output.substr(shorter.output.find("\"n\":")), plain.output.substr(plain.output.find("\"n\":")));
  const Result text = run("evaluate --theta 1 --rho 600 --trials 1 --threads 1 --set mean_run_duration=0.5");
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_THAT(text.output, HasSubstr("settings for every variant: mean_run_duration = 0.5"));
}

TEST_F(Cli, EvaluateSetRefusesWhatItCannotApplyInOneLine) {
  const std::string base = "evaluate --theta 1 --rho 600 --trials 1 --threads 1";
  expect_one_line_error(run(base + " --set wheel=1"), "--set", "'wheel' is not a scenario setting");
  EXPECT_THAT(run(base + " --set wheel=1").output, HasSubstr("mean_run_duration"));
  expect_one_line_error(run(base + " --set rho=3"), "--set rho=3", "--rho");
  expect_one_line_error(run(base + " --set decision_period"), "--set decision_period", "KEY=VALUE");
  expect_one_line_error(run(base + " --set decision_period=abc"), "--set", "'abc' is not a finite number");
  expect_one_line_error(run(base + " --set ir_noise=nan"), "--set", "'nan' is not a finite number");
  expect_one_line_error(run(base + " --set ir_noise=0.1,ir_noise=0.2"), "ir_noise", "twice");
  // A value the scenario refuses: the evaluation is invalid and says why, exit non-zero.
  const Result fractional = run(base + " --set decision_period=10.05");
  EXPECT_NE(fractional.status, 0);
  EXPECT_THAT(fractional.output, AllOf(HasSubstr("invalid evaluation"), HasSubstr("decision_period")));
}

TEST_F(Cli, SimulateWritesNoFileUnlessAskedTo) {
  const std::filesystem::path before = std::filesystem::current_path();
  std::filesystem::current_path(dir_);
  const Result r = run("simulate --duration 10");
  std::filesystem::current_path(before);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote no files"));
  EXPECT_TRUE(std::filesystem::is_empty(dir_)) << "nothing in the working directory";
}

TEST(Usage, AMisspeltCommandIsNamedWithTheNearestOne) {
  const Result r = run("simulat --seed 3");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output,
            "swarmtune: error: unknown command 'simulat' (did you mean simulate?); commands: simulate, "
            "calibrate, capacity, evaluate, model, evolve, refine, landscape, compare, experiment, "
            "fit-sim, report, irace-runner, irace-setup, parameters, help\n");
  const Result nested = run("model odee");
  EXPECT_EQ(nested.status, 2);
  EXPECT_THAT(nested.output, HasSubstr("unknown model command 'odee' (did you mean ode?)"));
}

TEST(Usage, HelpOfASubcommandOfACommandWithoutAnyNamesTheCommandsFlags) {
  const Result r = run("help evolve resume");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, "swarmtune: error: help: evolve has no subcommand 'resume'; its flags: swarmtune help evolve\n");
}

TEST(Usage, AMisspeltOptionIsNamedBeforeAMissingRequiredOne) {
  const Result r = run("evaluate --theta 1 --rh 600");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.output, "swarmtune: error: evaluate: unknown option --rh (did you mean --rho?)\n");
  const Result missing = run("evaluate --theta 1");
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(missing.output, "swarmtune: error: --rho is required (swarmtune help evaluate lists the flags)\n");
  const Result far = run("evaluate --theta 1 --rho 600 --zzzzzzzz 3");
  EXPECT_EQ(far.output, "swarmtune: error: evaluate: unknown option --zzzzzzzz\n") << "no suggestion when none is near";
}

TEST(Usage, HelpVersionAndExitCodes) {
  const Result help = run("help");
  EXPECT_EQ(help.status, 0);
  EXPECT_THAT(help.output, HasSubstr("evolve"));
  EXPECT_THAT(help.output, HasSubstr("Exit codes: 0 success; 2 error"));
  EXPECT_THAT(help.output, HasSubstr("130 stopped by Ctrl-C"));
  const Result evolve = run("help evolve");
  EXPECT_EQ(evolve.status, 0);
  EXPECT_THAT(evolve.output, HasSubstr("--generations"));
  const Result nested = run("help model ode");
  EXPECT_EQ(nested.status, 0);
  EXPECT_THAT(nested.output, HasSubstr("Usage: ode"));
  const Result typo = run("help evolv");
  EXPECT_EQ(typo.status, 2);
  EXPECT_THAT(typo.output, HasSubstr("help: unknown command 'evolv' (did you mean evolve?)"));
  for (const char* flag : {"-V", "--version"}) {
    const Result v = run(flag);
    EXPECT_EQ(v.status, 0) << flag;
    EXPECT_EQ(v.output, "swarmtune 0.1\n") << flag;
  }
}

// A folder a running swarmtune holds (its lock file locked: flock(1) holds it here, as a live evolve
// or experiment would) takes no other writer: simulate refuses an output inside it, naming the
// folder, and a second experiment into it is refused before it runs anything; once the lock is
// free, the same experiment folder is the experiment's own lock's (removed when it finishes).
TEST_F(Cli, NothingWritesIntoAFolderALiveRunHolds) {
  std::filesystem::create_directories(dir_ / "run");
  const std::string lock = "flock -o '" + path("run/lock") + "' '" + SWARMTUNE_BINARY + "' ";
  const Result inside = swarmtune::test::shell(lock + "simulate '" + kFig4ab + "' --duration 10 --out '" +
                                               path("run/evaluations.jsonl") + "'");
  EXPECT_EQ(inside.status, 2) << inside.output;
  EXPECT_THAT(inside.output,
              HasSubstr("it is inside " + path("run") + ", the folder of a swarmtune run that is still going"));
  EXPECT_FALSE(std::filesystem::exists(path("run/evaluations.jsonl")));
  const Result second = swarmtune::test::shell(lock + "experiment table1 --quick --out '" + path("run") + "'");
  EXPECT_EQ(second.status, 2) << second.output;
  EXPECT_THAT(second.output, HasSubstr("another swarmtune experiment is writing into " + path("run")));
  // Free: simulate writes there, and leaves the folder's lock file as it found it.
  const Result free = run("simulate '" + kFig4ab + "' --duration 10 --out '" + path("run/trace.csv") + "'");
  EXPECT_EQ(free.status, 0) << free.output;
}

}  // namespace
