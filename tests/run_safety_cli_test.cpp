// A run that loses nothing and never hangs, end to end (results/RELIABILITY.md §7) (SWARMTUNE_BINARY): no lost result (a run folder is never replaced unasked,
// outputs are regular files, checked before any work), no hang (inputs that are not regular files
// are refused at once; model ssa and fig1 refuse what cannot finish; SIGTERM in evolve's held-out
// stage exits 143 at once), no silent nonsense (repeated or empty list items, capacity --seed -1,
// a landscape grid compared by value, a garbage landscape cell named by line and column).
//
// Every command here is refused before its work or runs on the model engine with one trial, so
// each test takes well under a second; the SIGTERM one stops a held-out stage a second after it
// starts.

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::Result;
using swarmtune::test::slurp;
using swarmtune::test::spawn;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

// The binary under `timeout`: a command that would hang (a read of /dev/zero, a FIFO) fails the
// test with status 124 instead of stalling the suite.
Result run(const std::string& args) {
  return swarmtune::test::shell(std::string("timeout 20 '") + SWARMTUNE_BINARY + "' " + args);
}

// One error line, status 2, naming every one of `parts`.
void expect_refused(const Result& r, const std::vector<std::string>& parts, const std::string& what) {
  EXPECT_EQ(r.status, 2) << what << "\n" << r.output;
  EXPECT_THAT(r.output, HasSubstr("swarmtune: error: ")) << what;
  for (const std::string& p : parts) EXPECT_THAT(r.output, HasSubstr(p)) << what;
}

class RunSafetyCli : public swarmtune::test::TempDirTest {
 protected:
  RunSafetyCli() : TempDirTest("swarmtune_run_safety_") {}
  void SetUp() override {
    if (!swarmtune::test::have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
  std::string path(const std::string& name) const { return "'" + (dir_ / name).string() + "'"; }
  // A FIFO with no writer: a reader that opens it blocking would wait forever.
  std::string fifo(const std::string& name) const {
    const std::string p = (dir_ / name).string();
    EXPECT_EQ(::mkfifo(p.c_str(), 0644), 0);
    return p;
  }
};

const std::string kEvolve =
    "evolve --engine model --population 4 --generations 1 --trials 1 --held-out-trials 1 "
    "--threads 1 --quiet --out ";

// ---- lost results ------------------------------------------------------------------------------

TEST_F(RunSafetyCli, EvolveIntoAFolderHoldingARunWithoutCheckpointIsRefusedUnlessReplaced) {
  const fs::path run_dir = dir_ / "run";
  fs::create_directories(run_dir);
  std::ofstream(run_dir / "best.json") << "{\"theta\": 0.5}\n";
  const std::string rows = "generation,best_theta\n0,0.5\n";  // a header and a row: a result
  std::ofstream(run_dir / "generations.csv") << rows;
  const Result r = run(kEvolve + path("run"));
  expect_refused(r, {run_dir.string(), "best.json", "generations.csv", "no checkpoint.json", "--replace"},
                 "evolve over a run");
  EXPECT_EQ(slurp(run_dir / "best.json"), "{\"theta\": 0.5}\n");  // untouched
  EXPECT_EQ(slurp(run_dir / "generations.csv"), rows);
  EXPECT_FALSE(fs::exists(run_dir / "checkpoint.json"));

  const Result replaced = run(kEvolve + path("run") + " --replace");
  EXPECT_EQ(replaced.status, 0) << replaced.output;
  EXPECT_THAT(slurp(run_dir / "generations.csv"), HasSubstr("generation,"));
  // A checkpointed run is replaced only when asked, too; --resume and --replace exclude each other.
  expect_refused(run(kEvolve + path("run")), {"checkpoint.json", "--resume", "--replace"}, "checkpointed");
  EXPECT_EQ(run(kEvolve + path("run") + " --replace").status, 0);
  expect_refused(run(kEvolve + path("run") + " --replace --resume"), {"--resume or --replace"}, "both");

  // What a run killed before its first checkpoint leaves is no result: a fresh run goes ahead.
  fs::create_directories(dir_ / "torn");
  std::ofstream(dir_ / "torn" / "generations.csv") << "generation,best_theta\n";
  std::ofstream(dir_ / "torn" / "evaluations.jsonl") << "";
  const Result torn = run(kEvolve + path("torn"));
  EXPECT_EQ(torn.status, 0) << torn.output;
}

TEST_F(RunSafetyCli, RefineAndCompareRefuseAnOutHoldingEarlierResultsUnlessReplaced) {
  fs::create_directories(dir_ / "r");
  std::ofstream(dir_ / "r" / "best.json") << "{}\n";
  const std::string refine =
      "refine --engine model --trials 1 --threads 1 --held-out-trials 1 --theta 0.9 "
      "--rho 600 --algorithm LN_SBPLX --budget 4 --out " +
      path("r");
  expect_refused(run(refine), {"--out " + (dir_ / "r").string(), "refine run", "best.json", "--replace"}, "refine");
  EXPECT_EQ(slurp(dir_ / "r" / "best.json"), "{}\n");
  const Result again = run(refine + " --replace");
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_THAT(slurp(dir_ / "r" / "best.json"), HasSubstr("\"algorithm\""));

  fs::create_directories(dir_ / "c");
  std::ofstream(dir_ / "c" / "compare.json") << "{}\n";
  expect_refused(run("compare --engine model --trials 1 --optimisers LN_SBPLX --budget 4 --repeats 1 "
                     "--held-out-trials 1 --out " +
                     path("c")),
                 {"--out " + (dir_ / "c").string(), "compare run", "compare.json", "--replace"}, "compare");
  EXPECT_EQ(slurp(dir_ / "c" / "compare.json"), "{}\n");
}

TEST_F(RunSafetyCli, OutputThatIsNotARegularFileIsRefusedBeforeAnyWork) {
  const std::string pipe = fifo("pipe");
  fs::create_directories(dir_ / "adir");
  std::ofstream(dir_ / "plain") << "x\n";
  // Each refused before its simulation (the run would print its settings line first).
  for (const std::string flag : {"--out", "--poses", "--svg", "--html"}) {
    const Result r = run("simulate --duration 10 " + flag + " '" + pipe + "'");
    expect_refused(r, {flag + " " + pipe, "FIFO", "regular file"}, flag);
    EXPECT_THAT(r.output, Not(HasSubstr("simulate: "))) << flag;
  }
  expect_refused(run("simulate --duration 10 --out " + path("adir")), {"it is a directory"}, "directory");
  expect_refused(run("simulate --duration 10 --out " + path("adir") + "/"), {"names a directory"}, "slash");
  expect_refused(run("simulate --duration 10 --out " + path("plain") + "/t.csv"), {"plain is a regular file"},
                 "under a file");
  expect_refused(run("simulate --duration 10 --out " + path("t.csv") + " --poses " + path("t.csv")),
                 {"--poses", "also given to --out"}, "one file twice");
  expect_refused(run("calibrate --out '" + pipe + "'"), {"--out " + pipe, "FIFO"}, "calibrate");
  expect_refused(run("capacity --csv '" + pipe + "'"), {"--out " + pipe, "FIFO"}, "capacity");
  expect_refused(run("model ode --radii 0.2,0.3 --out '" + pipe + "'"), {"--out " + pipe, "FIFO"}, "model ode");
  expect_refused(run("landscape --engine model --trials 1 --theta 0:1:2 --log-rho 0:9:2 --out '" + pipe + "'"),
                 {"--out " + pipe, "FIFO"}, "landscape");
  expect_refused(run(kEvolve + path("plain")), {"--out", "plain", "regular file; it must name a directory"}, "evolve");
  expect_refused(run("model fig1 --trials 1 --points 2 --out " + path("plain")), {"--out", "regular file"}, "fig1");
  EXPECT_EQ(slurp(dir_ / "plain"), "x\n");
  struct stat info {};
  ASSERT_EQ(::stat(pipe.c_str(), &info), 0);
  EXPECT_TRUE(S_ISFIFO(info.st_mode));  // never replaced by a regular file
  // A device node, where this process may make one (as root): never replaced either.
  const std::string device = (dir_ / "null").string();
  if (::mknod(device.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0) {
    expect_refused(run("simulate --duration 10 --out '" + device + "'"), {"character device"}, "device");
    ASSERT_EQ(::stat(device.c_str(), &info), 0);
    EXPECT_TRUE(S_ISCHR(info.st_mode));
  }
}

TEST_F(RunSafetyCli, ASimulateWritingAFileRefusesASecondOneAndLeavesNoLockBehind) {
  const std::string lock = (dir_ / "svg.svg.lock").string();
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);  // what a running simulate holds
  const Result second = run("simulate --duration 10 --out " + path("t.csv") + " --svg " + path("svg.svg"));
  expect_refused(second, {"--svg " + (dir_ / "svg.svg").string(), "another swarmtune simulate is writing it"}, "held");
  EXPECT_FALSE(fs::exists(dir_ / "t.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "t.csv.lock"));  // the refused run's own lock went with it
  ::close(fd);
  fs::remove(lock);
  const Result first = run("simulate --duration 10 --out " + path("t.csv") + " --svg " + path("svg.svg"));
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_TRUE(fs::exists(dir_ / "t.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "t.csv.lock"));
  EXPECT_FALSE(fs::exists(dir_ / "svg.svg.lock"));
}

// ---- hangs -------------------------------------------------------------------------------------

TEST_F(RunSafetyCli, InputThatIsNotARegularFileIsRefusedAtOnceNamingIt) {
  const std::string pipe = fifo("pipe");
  for (const std::string& input : {std::string("/dev/zero"), pipe}) {
    for (const std::string& command :
         {"simulate " + input, "calibrate " + input, "evaluate --engine model --theta 1 --rho 600 " + input,
          "evolve " + input + " --out " + path("e"),
          "refine --engine model --algorithm LN_SBPLX --budget 10 --from " + input,
          "experiment fig4c --quick --out " + path("x") + " --params-from " + input,
          "model ode --radii 0.2,0.3 --capacity-from " + input, "experiment fig4c --config " + input}) {
      const Result r = run(command);
      expect_refused(r, {input, "not a regular file"}, command);
    }
  }
}

TEST_F(RunSafetyCli, ModelRunsThatCannotFinishAreRefusedUpFront) {
  expect_refused(run("model ssa --radii 0.2,0.3 --duration 1e12 --sample-period 1e6"),
                 {"duration = 1000000000000 s with N = 10", "at most 1e+10 per run"}, "ssa duration");
  expect_refused(run("model ssa --radii 0.2,0.3 --robots 2000000000"), {"N = 2000000000", "at most 1e+10"}, "ssa N");
  expect_refused(run("model fig1 --durations 1e12 --out " + path("f")), {"duration = 1000000000000 s", "at most"},
                 "fig1 T");
  expect_refused(run("model fig1 --trials 100000000 --points 100000 --out " + path("f")),
                 {"trials = 100000000", "at most 1e+11 per curve"}, "fig1 work");
  expect_refused(run("model ode --radii 0.2,0.3 --duration 10 --sample-period 100"),
                 {"sample_period = 100: must be <= duration (10 s)"}, "ode period");
  EXPECT_FALSE(fs::exists(dir_ / "f"));
}

// Waits (up to 60 s) until `log` shows `text`, waits `settle` more, runs `before`, sends SIGTERM to
// `pid` and reaps it: its raw wait status and the seconds from the signal to its exit.
struct Stopped {
  int raw = 0;
  double seconds = 0.0;
};
Stopped sigterm_once_logged(pid_t pid, const std::string& log, const std::string& text,
                            std::chrono::milliseconds settle, const std::function<void()>& before = {}) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && slurp(log).find(text) == std::string::npos)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(settle);
  if (before) before();
  const auto signalled = std::chrono::steady_clock::now();
  ::kill(pid, SIGTERM);
  Stopped out;
  ::waitpid(pid, &out.raw, 0);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  return out;
}

TEST_F(RunSafetyCli, SigtermDuringTheHeldOutStageExits143AtOnce) {
  const fs::path out = dir_ / "run";
  const std::string log = (dir_ / "run.log").string();
  // One cheap generation, then a held-out stage of 2 × 50000 shared robot runs (many minutes).
  const pid_t pid = spawn({"evolve", "--population", "4", "--generations", "1", "--trials", "1", "--held-out-trials",
                           "50000", "--threads", "1", "--out", out.string()},
                          log);
  ASSERT_GE(pid, 0);
  // 200 ms: well inside the stage.
  const Stopped r = sigterm_once_logged(pid, log, "held-out stage: re-evaluating", std::chrono::milliseconds(200));
  ASSERT_TRUE(WIFEXITED(r.raw)) << slurp(log);
  EXPECT_EQ(WEXITSTATUS(r.raw), 143) << slurp(log);
  EXPECT_LT(r.seconds, 5.0) << "the stage ran on after SIGTERM";
  EXPECT_THAT(slurp(log), HasSubstr("interrupted in the held-out stage"));
  EXPECT_TRUE(fs::exists(out / "checkpoint.json"));
  EXPECT_FALSE(fs::exists(out / "best.json"));
}

// SIGTERM inside a training generation stops it between trials (the generation in flight is
// dropped, the checkpoint before it kept), not after the whole generation.
TEST_F(RunSafetyCli, SigtermInsideATrainingGenerationExits143AtOnceKeepingTheCheckpoint) {
  const fs::path out = dir_ / "run";
  const std::string log = (dir_ / "run.log").string();
  // Generation 0 is 8 genotypes × 2 variants × 40 paper-length trials on one thread: tens of seconds.
  const pid_t pid = spawn({"evolve", "--population", "8", "--generations", "2", "--trials", "40", "--held-out-trials",
                           "1", "--threads", "1", "--out", out.string()},
                          log);
  ASSERT_GE(pid, 0);
  // 500 ms into the generation; the checkpoint as it stands just before the signal.
  std::string checkpoint;
  const Stopped r = sigterm_once_logged(pid, log, "generation 0 running", std::chrono::milliseconds(500),
                                        [&] { checkpoint = slurp(out / "checkpoint.json"); });
  ASSERT_TRUE(WIFEXITED(r.raw)) << slurp(log);
  EXPECT_EQ(WEXITSTATUS(r.raw), 143) << slurp(log);
  EXPECT_LT(r.seconds, 5.0) << "the generation ran on after SIGTERM";
  EXPECT_THAT(slurp(log), HasSubstr("generation 0 was stopped part-way and is run again"));
  EXPECT_EQ(slurp(out / "checkpoint.json"), checkpoint);  // nothing of the dropped generation kept
  EXPECT_THAT(slurp(out / "generations.csv"), Not(HasSubstr("\n0,")));
}

// ---- silent nonsense ---------------------------------------------------------------------------

TEST_F(RunSafetyCli, RepeatedOrEmptyListItemsAreRefusedNamingTheFlag) {
  expect_refused(run("compare --engine model --trials 1 --optimisers ga,LN_SBPLX,ga --budget 4 --out " + path("c")),
                 {"--optimisers = 'ga,LN_SBPLX,ga': ga is given twice (item 3)"}, "optimisers twice");
  expect_refused(run("compare --engine model --trials 1 --optimisers ga,,LN_SBPLX --budget 4 --out " + path("c")),
                 {"--optimisers = 'ga,,LN_SBPLX': item 2 is empty"}, "optimisers empty");
  expect_refused(run(kEvolve + path("e") + " --sigma theta=0.1,theta=0.2"), {"--sigma theta=0.2: theta is given twice"},
                 "sigma twice");
  expect_refused(run("capacity --radii 0.1,0.2,0.1"), {"--radii: 0.1 is given twice (items 1 and 3)"}, "radii");
  expect_refused(run("model fig1 --robots 10,10 --out " + path("f")), {"--robots: 10 is given twice"}, "robots");
  expect_refused(run("model fig1 --durations 60,60 --out " + path("f")), {"--durations: 60 is given twice"},
                 "durations");
  expect_refused(
      run("landscape --engine model --out " + path("m.csv") + " --merge " + path("a.csv") + " " + path("a.csv")),
      {"--merge: " + (dir_ / "a.csv").string() + " is given twice"}, "merge");
  EXPECT_FALSE(fs::exists(dir_ / "c"));
  EXPECT_FALSE(fs::exists(dir_ / "f"));
}

TEST_F(RunSafetyCli, CapacitySeedIsCheckedLikeEveryOtherSeed) {
  const Result r = run("capacity --seed -1 --runs 1");
  expect_refused(r, {"is not a whole number in [0, 18446744073709551615]"}, "capacity --seed -1");
}

TEST_F(RunSafetyCli, ALandscapeGridWrittenDifferentlyIsTheSameGrid) {
  const std::string common = "landscape --engine model --trials 1 --threads 1 --log-rho 0:9:2 --out " + path("l.csv");
  ASSERT_EQ(run(common + " --theta 0:1:2").status, 0);
  const Result again = run(common + " --theta 0:1.0:2");
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("0 of 4 points to evaluate"));
  expect_refused(run(common + " --theta 0:0.5:2"), {"another protocol, seed, engine or grid"}, "another grid");
}

TEST_F(RunSafetyCli, AGarbageLandscapeCellForCompareIsNamedByLineAndColumn) {
  ASSERT_EQ(run("landscape --engine model --trials 1 --threads 1 --theta 0:1:2 --log-rho 0:9:2 --out " + path("l.csv"))
                .status,
            0);
  std::string csv = slurp(dir_ / "l.csv");
  const std::size_t row3 = csv.find('\n', csv.find('\n', csv.find('\n') + 1) + 1) + 1;  // line 4
  csv.replace(row3, csv.find(',', csv.find(',', row3) + 1) - row3, "1,0");              // keep i, j
  const std::size_t theta = csv.find(',', csv.find(',', row3) + 1) + 1;
  csv.replace(theta, csv.find(',', theta) - theta, "0.5x");
  std::ofstream(dir_ / "l.csv", std::ios::trunc) << csv;
  expect_refused(
      run("compare --engine model --trials 1 --optimisers LN_SBPLX --budget 4 --landscape " + path("l.csv") +
          " --out " + path("c")),
      {"--landscape " + (dir_ / "l.csv").string() + ": line 4, column 3 (theta) = '0.5x': must be a finite number"},
      "garbage cell");
}

TEST_F(RunSafetyCli, HeldOutTrialsOutOfRangeAreNamedByTheFlagOrByTheFileAndKey) {
  expect_refused(run("evolve --engine model --population 4 --generations 1 --trials 1 --held-out-trials 6000000 "
                     "--out " +
                     path("flag")),
                 {"--held-out-trials = 6000000: must be in [1, 1000000]"}, "flag");
  // The same number from a --space file's [ga] names the file and the key, not a flag never given.
  const std::string space = (dir_ / "space.toml").string();
  std::ofstream(space) << "[ga]\nheld_out_trials = 6000000\n"
                       << slurp(fs::path(SWARMTUNE_SOURCE_DIR) / "experiments/objective/space.toml");
  expect_refused(run("evolve --objective-command true --space '" + space + "' --out " + path("file")),
                 {space + ": ga.held_out_trials = 6000000: must be in [1, 10000]"}, "file");
}

// A program that fails on one held-out run: evolve and compare must not show that point as a
// number it never had. Valid fitness here is gain - 10 < 0, so 0 would rank the failed point first.
TEST_F(RunSafetyCli, AnInvalidHeldOutEvaluationIsSaidAndNeverRanksAboveAValidOne) {
  const std::string program = (dir_ / "objective.sh").string();
  const auto write_program = [&](int failing_run) {
    std::ofstream(program) << "#!/bin/sh\n"
                           << "n=$(cat '" << (dir_ / "count").string() << "' 2>/dev/null || echo 0)\n"
                           << "echo $((n + 1)) > '" << (dir_ / "count").string() << "'\n"
                           << "while [ $# -gt 0 ]; do [ \"$1\" = --gain ] && g=$2; shift; done\n"
                           << "if [ \"$n\" -eq " << failing_run << " ]; then echo 'run refused' >&2; exit 3; fi\n"
                           << "awk \"BEGIN { print $g - 10 }\"\n";
    fs::permissions(program, fs::perms::owner_all);
    fs::remove(dir_ / "count");
  };
  const std::string space = fs::path(SWARMTUNE_SOURCE_DIR) / "experiments/objective/space.toml";
  // evolve: 4 training runs, then the finalist's first held-out run fails.
  write_program(4);
  const Result evolved = run("evolve --objective-command '" + program + "' --space '" + space +
                             "' --population 4 --generations 1 --held-out-trials 2 --reevaluate-top 1 "
                             "--hall-of-fame 1 --threads 1 --out " +
                             path("evolve"));
  ASSERT_EQ(evolved.status, 0) << evolved.output;
  EXPECT_THAT(evolved.output, HasSubstr("held-out evaluation invalid (run 1 of 2 (seed "));
  EXPECT_THAT(evolved.output, HasSubstr("exit status 3; stderr: run refused)"));
  EXPECT_THAT(evolved.output, Not(HasSubstr("held-out fitness")));
  EXPECT_THAT(slurp(dir_ / "evolve" / "best.json"), HasSubstr("\"fitness\": null"));

  // compare: 2 × 12 training runs, then the first held-out run fails.
  write_program(24);
  const Result compared = run("compare --objective-command '" + program + "' --space '" + space +
                              "' --optimisers LN_SBPLX,LN_COBYLA --budget 12 --repeats 1 --held-out-trials 2 "
                              "--threads 1 --out " +
                              path("compare"));
  ASSERT_EQ(compared.status, 0) << compared.output;
  EXPECT_THAT(compared.output, HasSubstr("held-out points are invalid evaluations, counted as fitness -"));
  EXPECT_THAT(compared.output, HasSubstr("the lowest valid held-out fitness here"));
  std::istringstream runs(slurp(dir_ / "compare" / "runs.csv"));
  std::string line;
  std::getline(runs, line);
  ASSERT_THAT(line, ::testing::EndsWith(",training_fitness,held_out_fitness"));  // no paper region for a program
  int rows = 0;
  while (std::getline(runs, line)) {
    // held_out_fitness is the last field.
    const std::string held = line.substr(line.rfind(',') + 1);
    EXPECT_LT(std::stod(held), 0.0) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 8);  // 2 optimisers × 4 checkpoints
}

// The command line that started a run, given again with --resume, resumes it: the finalist counts
// a small population shrank at the start are the stored ones, not a flag never given.
TEST_F(RunSafetyCli, TheOriginalCommandLinePlusResumeResumes) {
  const std::string start =
      "evolve --engine model --population 8 --trials 1 --held-out-trials 1 --threads 1 --quiet --out " + path("run");
  ASSERT_EQ(run(start + " --generations 1").status, 0);
  const Result resumed = run(start + " --generations 2 --resume");
  EXPECT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_THAT(resumed.output, Not(HasSubstr("reevaluate_top")));
  EXPECT_THAT(slurp(dir_ / "run" / "checkpoint.json"), HasSubstr("\"next_generation\": 2"));
}

}  // namespace
