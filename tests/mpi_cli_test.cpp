// End-to-end tests of the MPI backend (fitness/cluster.h): `mpirun -np 3 swarmtune ...` against
// the same command in one process, computed in the same test (never against stored numbers, which
// change with the simulator). Three ranks on this machine's cores (--oversubscribe), tiny runs.
// SWARMTUNE_MPIRUN is CMake's MPIEXEC_EXECUTABLE. The flags: run as root (containers, CI), more
// ranks than cores, shared memory only (no network probing; no single-copy mechanism, which
// needs ptrace rights a container may lack), and no binding to one core, so --threads is honoured.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/cli.h"

#ifndef SWARMTUNE_MPIRUN
#error "SWARMTUNE_MPIRUN must be defined (tests/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;
using swarmtune::test::without_wall;

const std::vector<std::string> kMpiFlags = {"--allow-run-as-root",
                                            "--oversubscribe",
                                            "--mca",
                                            "btl",
                                            "self,vader",
                                            "--mca",
                                            "btl_vader_single_copy_mechanism",
                                            "none",
                                            "--bind-to",
                                            "none",
                                            "-np",
                                            "3"};

// `mpirun FLAGS swarmtune args 2>&1`.
Result mpirun(const std::string& args) {
  std::string command = std::string("'") + SWARMTUNE_MPIRUN + "'";
  for (const std::string& f : kMpiFlags) command += " " + f;
  command += std::string(" '") + SWARMTUNE_BINARY + "' " + args;
  return swarmtune::test::shell(command);
}

long count_lines(const fs::path& p) {
  const std::string text = slurp(p);
  return static_cast<long>(std::count(text.begin(), text.end(), '\n'));
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

// The paper's protocol with 600 s trials: a generation of 8 genotypes × 2 + 2 trials is quick.
std::string short_protocol() {
  std::string text = slurp(fs::path(SWARMTUNE_SOURCE_DIR) / "experiments/protocols/paper.toml");
  const std::string from = "duration = 3600.0", to = "duration = 600.0 ";
  const std::size_t at = text.find(from);
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

void expect_same_run(const fs::path& a, const fs::path& b) {
  for (const char* f : {"config.toml", "evaluations.jsonl", "best.json"}) EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  EXPECT_EQ(without_wall(slurp(a / "generations.csv")), without_wall(slurp(b / "generations.csv")));
  EXPECT_GT(count_lines(a / "evaluations.jsonl"), 0);
}

class MpiCli : public swarmtune::test::TempDirTest {
 protected:
  MpiCli() : TempDirTest("swarmtune_mpi_") {}
  void SetUp() override {
    TempDirTest::SetUp();
    protocol_ = (dir_ / "short.toml").string();
    write(protocol_, short_protocol());
    ASSERT_NE(slurp(protocol_).find("duration = 600.0"), std::string::npos);
  }
  std::string protocol_;
};

TEST_F(MpiCli, EvolveOnThreeRanksWritesTheSingleProcessBytes) {
  const std::string run_flags = "evolve '" + protocol_ +
                                "' --generations 3 --population 8 "
                                "--trials 2 --held-out-trials 3 --seed 5 --quiet ";
  const Result one = run(run_flags + "--threads 1 --out '" + (dir_ / "one").string() + "'");
  ASSERT_EQ(one.status, 0) << one.output;
  const Result three = mpirun(run_flags + "--threads 2 --out '" + (dir_ / "mpi").string() + "'");
  ASSERT_EQ(three.status, 0) << three.output;
  expect_same_run(dir_ / "one", dir_ / "mpi");
  EXPECT_EQ(count_lines(dir_ / "mpi" / "generations.csv"), 4);
}

TEST_F(MpiCli, LandscapeOnThreeRanksWritesTheSingleProcessBytes) {
  const std::string flags = "landscape '" + protocol_ +
                            "' --theta 0:1:3 --log-rho 0:6:4 --trials 2 "
                            "--batch 5 --seed 9 ";
  const Result one = run(flags + "--threads 2 --out '" + (dir_ / "one.csv").string() + "'");
  ASSERT_EQ(one.status, 0) << one.output;
  const Result three = mpirun(flags + "--threads 1 --out '" + (dir_ / "mpi.csv").string() + "'");
  ASSERT_EQ(three.status, 0) << three.output;
  EXPECT_EQ(count_lines(dir_ / "mpi.csv"), 13);
  EXPECT_EQ(slurp(dir_ / "one.csv"), slurp(dir_ / "mpi.csv"));
}

TEST_F(MpiCli, EvaluateOnThreeRanksPrintsTheSingleProcessFitness) {
  const std::string flags = "evaluate '" + protocol_ + "' --theta 0.8 --rho 2000 --trials 5 --json ";
  const Result one = run(flags + "--threads 1");
  const Result three = mpirun(flags + "--threads 1");
  ASSERT_EQ(one.status, 0) << one.output;
  ASSERT_EQ(three.status, 0) << three.output;
  // Everything up to the wall time (the JSON's last keys are threads and wall_s).
  const auto head = [](const std::string& s) { return s.substr(0, s.find("\"threads\"")); };
  EXPECT_EQ(head(one.output), head(three.output));
  EXPECT_THAT(one.output, ::testing::HasSubstr("\"simulations\":10"));
  // An N-dimensional space's further settings travel to the workers too.
  const std::string set = flags + "--set mean_run_duration=0.5,ir_noise=0.2 ";
  const Result one_set = run(set + "--threads 1");
  const Result three_set = mpirun(set + "--threads 1");
  ASSERT_EQ(one_set.status, 0) << one_set.output;
  ASSERT_EQ(three_set.status, 0) << three_set.output;
  EXPECT_EQ(head(one_set.output), head(three_set.output));
  EXPECT_THAT(three_set.output, ::testing::HasSubstr("\"mean_run_duration\":0.5"));
  EXPECT_NE(head(one_set.output), head(one.output));
}

// refine (one genotype per batch) and compare (several optimisers' batches at once, taking
// turns on the job): every file but the wall times.
TEST_F(MpiCli, RefineAndCompareOnThreeRanksWriteTheSingleProcessFiles) {
  const std::string refine = "refine '" + protocol_ +
                             "' --theta 0.7 --rho 1000 --algorithm LN_SBPLX "
                             "--budget 60 --trials 3 --threads 1 --out ";
  ASSERT_EQ(run(refine + "'" + (dir_ / "r1").string() + "'").status, 0);
  const Result r = mpirun(refine + "'" + (dir_ / "r3").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "r1" / "evaluations.csv"), slurp(dir_ / "r3" / "evaluations.csv"));
  EXPECT_GT(count_lines(dir_ / "r3" / "evaluations.csv"), 2);
  const std::string compare = "compare '" + protocol_ +
                              "' --optimisers ga,LN_SBPLX --budget 48 "
                              "--repeats 2 --trials 2 --held-out-trials 3 --checkpoints 2 --threads 2 --out ";
  ASSERT_EQ(run(compare + "'" + (dir_ / "c1").string() + "'").status, 0);
  const Result c = mpirun(compare + "'" + (dir_ / "c3").string() + "'");
  ASSERT_EQ(c.status, 0) << c.output;
  for (const char* f : {"runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv"})
    EXPECT_EQ(slurp(dir_ / "c1" / f), slurp(dir_ / "c3" / f)) << f;
}

// A program as the objective (--objective-command): its runs go out over the ranks like a
// simulator's batch, and every file is the single process's. The program logs the rank that ran
// it (Open MPI's OMPI_COMM_WORLD_RANK, inherited from the rank's process), so the test also sees
// that the workers, not only rank 0, ran some.
TEST_F(MpiCli, AProgramsRunsGoOverTheRanksAndWriteTheSingleProcessFiles) {
  const fs::path program = dir_ / "objective.sh";
  write(program,
        "#!/bin/sh\n"
        "echo \"${OMPI_COMM_WORLD_RANK:-none}\" >> '" +
            (dir_ / "ranks.log").string() +
            "'\n"
            "exec '" +
            std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/objective/example.py' \"$@\"\n");
  fs::permissions(program, fs::perms::owner_all);
  const std::string space = std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/objective/space.toml";
  const std::string flags = "evolve --objective-command '" + program.string() + "' --space '" + space +
                            "' --population 8 --generations 2 --objective-trials 2 --held-out-trials 3 "
                            "--reevaluate-top 2 --hall-of-fame 1 --seed 4 --quiet ";
  const Result one = run(flags + "--threads 1 --out '" + (dir_ / "one").string() + "'");
  ASSERT_EQ(one.status, 0) << one.output;
  fs::remove(dir_ / "ranks.log");
  const Result three = mpirun(flags + "--threads 1 --out '" + (dir_ / "mpi").string() + "'");
  ASSERT_EQ(three.status, 0) << three.output;
  expect_same_run(dir_ / "one", dir_ / "mpi");
  const std::string ranks = slurp(dir_ / "ranks.log");
  for (const char* rank : {"0\n", "1\n", "2\n"}) EXPECT_NE(ranks.find(rank), std::string::npos) << ranks;

  // refine and compare on a program, over the ranks, write the single process's files too.
  const std::string refine =
      "refine --objective-command '" + program.string() + "' --space '" + space +
      "' --algorithm LN_SBPLX --start theta=0.5,rho=1000 --budget 20 --held-out-trials 3 --threads 1 --out ";
  ASSERT_EQ(run(refine + "'" + (dir_ / "r1").string() + "'").status, 0);
  const Result r = mpirun(refine + "'" + (dir_ / "r3").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "r1" / "evaluations.csv"), slurp(dir_ / "r3" / "evaluations.csv"));
  const std::string compare = "compare --objective-command '" + program.string() + "' --space '" + space +
                              "' --optimisers ga,LN_SBPLX --budget 24 --repeats 2 --held-out-trials 2 "
                              "--checkpoints 2 --threads 2 --out ";
  ASSERT_EQ(run(compare + "'" + (dir_ / "c1").string() + "'").status, 0);
  const Result c = mpirun(compare + "'" + (dir_ / "c3").string() + "'");
  ASSERT_EQ(c.status, 0) << c.output;
  for (const char* f : {"runs.csv", "evaluations.csv", "curve.csv", "table.csv", "tests.csv"})
    EXPECT_EQ(slurp(dir_ / "c1" / f), slurp(dir_ / "c3" / f)) << f;
}

// The figures whose points are batches of trials (4C's choices, 4D's and 5C's times) send each
// point's trials over the ranks: every file they write is the single process's, and the progress
// lines say that other ranks ran some of them.
TEST_F(MpiCli, FigurePointsGoOverTheRanksAndWriteTheSingleProcessFiles) {
  for (const char* name : {"fig4c", "fig4d", "fig5c"}) {
    const std::string flags = std::string("experiment ") + name + " --quick --seed 3 --threads 1 --out ";
    const fs::path one = dir_ / (std::string(name) + "-one"), three = dir_ / (std::string(name) + "-mpi");
    const Result a = run(flags + "'" + one.string() + "'");
    ASSERT_EQ(a.status, 0) << a.output;
    const Result b = mpirun(flags + "'" + three.string() + "'");
    ASSERT_EQ(b.status, 0) << b.output;
    EXPECT_THAT(a.output, ::testing::Not(::testing::HasSubstr("on other ranks")));
    EXPECT_THAT(b.output, ::testing::ContainsRegex("runs, [1-9][0-9]* on other ranks"));
    std::vector<std::string> files;
    for (const fs::directory_entry& e : fs::directory_iterator(one)) {
      files.push_back(e.path().filename().string());
      EXPECT_EQ(slurp(e.path()), slurp(three / e.path().filename())) << name << ": " << files.back();
    }
    EXPECT_GE(files.size(), 3u) << name;  // a point table, its settings record, summary.json
  }
}

// A simulation that fails on a worker (resources that random placement cannot fit, which only
// running the trial finds) is the same invalid evaluation, with the same one-line error and exit
// code, as in one process; and the job ends instead of hanging.
TEST_F(MpiCli, AFailingSimulationOnAWorkerGivesTheSingleProcessError) {
  const fs::path bad = dir_ / "unplaceable.toml";
  write(bad,
        "name = \"unplaceable\"\n[scenario]\nrobots = 4\narena_radius = 0.64\nduration = 60.0\n"
        "[[variants]]\nname = \"tight\"\ntrials = 6\n"
        "[[variants.resources]]\nradius = 0.3\nx = 0.0\ny = 0.0\n"
        "[[variants.resources]]\nradius = 0.25\ntarget = true\n");
  const std::string flags = "evaluate '" + bad.string() + "' --theta 1 --rho 600 --threads 1";
  const Result one = run(flags);
  const Result three = mpirun(flags);
  ASSERT_EQ(one.status, 2) << one.output;
  EXPECT_EQ(three.status, 2) << three.output;
  const std::string line = swarmtune::test::lines(one.output).back();
  EXPECT_THAT(line, ::testing::HasSubstr("swarmtune: error: invalid evaluation: variant tight trial 0"));
  EXPECT_THAT(line, ::testing::HasSubstr("could not place the resources"));
  EXPECT_THAT(three.output, ::testing::HasSubstr(line));
}

TEST_F(MpiCli, ABadGenotypeGivesTheSingleProcessErrorAndEndsTheJob) {
  const std::string flags = "evaluate '" + protocol_ + "' --theta 1.5 --rho 600 --threads 1";
  const Result one = run(flags);
  const Result three = mpirun(flags);
  ASSERT_EQ(one.status, 2) << one.output;
  EXPECT_EQ(three.status, 2) << three.output;
  const std::string line = swarmtune::test::lines(one.output).back();
  EXPECT_THAT(line, ::testing::HasSubstr("--theta = 1.5"));
  EXPECT_THAT(three.output, ::testing::HasSubstr(line));
}

// The pids of mpirun's children and their ranks (Open MPI sets OMPI_COMM_WORLD_RANK).
std::vector<std::pair<pid_t, int>> ranks_of(pid_t mpirun_pid) {
  std::vector<std::pair<pid_t, int>> out;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    std::ifstream stat(e.path() / "stat");
    std::string text((std::istreambuf_iterator<char>(stat)), {});
    const std::size_t close = text.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(text.substr(close + 2));
    char state = 0;
    pid_t parent = 0;
    rest >> state >> parent;
    if (parent != mpirun_pid) continue;
    const std::string environ = slurp(e.path() / "environ");
    const std::string key = "OMPI_COMM_WORLD_RANK=";
    const std::size_t at = environ.find(key);
    if (at != std::string::npos) out.emplace_back(std::stoi(name), std::stoi(environ.substr(at + key.size())));
  }
  return out;
}

// `mpirun FLAGS swarmtune ARGS` in the background, its output into `log`, with `env`
// ("NAME=VALUE") added to its environment (mpirun passes it on to the ranks).
pid_t start_mpirun(const std::vector<std::string>& swarmtune_args, const std::string& log,
                   const std::vector<std::string>& env = {}) {
  std::vector<std::string> args = {SWARMTUNE_MPIRUN};
  args.insert(args.end(), kMpiFlags.begin(), kMpiFlags.end());
  args.emplace_back(SWARMTUNE_BINARY);
  args.insert(args.end(), swarmtune_args.begin(), swarmtune_args.end());
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    for (const std::string& e : env) ::putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// Waits until generation 0 of the run in `out` is on disk (generation 1 is then in flight), then
// returns rank 1's pid (0 if none was found).
pid_t rank1_once_generation0_is_written(pid_t mpirun_pid, const fs::path& out) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while (std::chrono::steady_clock::now() < deadline &&
         (!fs::exists(out / "generations.csv") || count_lines(out / "generations.csv") < 2))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  for (const auto& [p, rank] : ranks_of(mpirun_pid))
    if (rank == 1) return p;
  return 0;
}

// Paper-length trials, so a generation (16 genotypes × 4 trials) is in flight for a while.
const std::vector<std::string> kLongEvolve = {"evolve", "--generations",     "4",    "--population", "16", "--trials",
                                              "2",      "--held-out-trials", "2",    "--seed",       "3",  "--threads",
                                              "1",      "--quiet",           "--out"};

TEST_F(MpiCli, AKilledWorkerEndsTheJobAndResumeFinishesWithTheSameBytes) {
  const fs::path killed = dir_ / "killed";
  std::vector<std::string> args = kLongEvolve;
  args.push_back(killed.string());
  const std::string log = (dir_ / "killed.log").string();
  const pid_t pid = start_mpirun(args, log);
  ASSERT_GT(pid, 0);
  const pid_t worker = rank1_once_generation0_is_written(pid, killed);
  const long on_disk = count_lines(killed / "generations.csv");
  ASSERT_GT(worker, 0) << "no rank 1 among mpirun's children";
  ::kill(worker, SIGKILL);
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  const std::string output = slurp(log);
  ASSERT_TRUE(WIFEXITED(raw)) << output;
  EXPECT_NE(WEXITSTATUS(raw), 0) << output;
  EXPECT_THAT(output, ::testing::HasSubstr("rank 1"));
  EXPECT_THAT(output, ::testing::HasSubstr("signal 9"));
  // Nothing checkpointed before the kill is lost; the run did not finish.
  EXPECT_GE(count_lines(killed / "generations.csv"), on_disk);
  EXPECT_LT(count_lines(killed / "generations.csv"), 5);

  // Resumed under mpirun again (one-process resume is evolve_cli_tests'), on another thread count.
  const Result resumed = mpirun("evolve --resume --quiet --threads 2 --out '" + killed.string() + "'");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  const Result straight =
      run("evolve --generations 4 --population 16 --trials 2 --held-out-trials 2 "
          "--seed 3 --threads 2 --quiet --out '" +
          (dir_ / "straight").string() + "'");
  ASSERT_EQ(straight.status, 0) << straight.output;
  expect_same_run(killed, dir_ / "straight");
}

// Sends `signal` to `target`, then waits up to 60 s for mpirun (`pid`) to end. Returns its raw
// wait status and the seconds it took, or nullopt (mpirun killed) if it ran on.
struct Ended {
  int raw = 0;
  double seconds = 0.0;
};
std::optional<Ended> signal_and_wait(pid_t target, int signal, pid_t pid) {
  ::kill(target, signal);
  const auto sent = std::chrono::steady_clock::now();
  Ended out;
  while (::waitpid(pid, &out.raw, WNOHANG) == 0 && std::chrono::steady_clock::now() - sent < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  if (out.seconds < 60) return out;
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &out.raw, 0);
  return std::nullopt;
}

// A stopped worker (SIGSTOP: no crash, so mpirun sees nothing wrong) sends no heartbeat: rank 0
// ends the job after SWARMTUNE_MPI_TIMEOUT seconds with one error naming the rank, instead of
// waiting for it forever; the checkpoint is intact.
TEST_F(MpiCli, AStoppedWorkerEndsTheJobAfterTheTimeOutNamingItsRank) {
  const fs::path stopped = dir_ / "stopped";
  // 1000 generations: the run cannot end before rank 1 is stopped, however loaded the machine.
  std::vector<std::string> args = kLongEvolve;
  args[2] = "1000";
  args.push_back(stopped.string());
  const std::string log = (dir_ / "stopped.log").string();
  const pid_t pid = start_mpirun(args, log, {"SWARMTUNE_MPI_TIMEOUT=3"});
  ASSERT_GT(pid, 0);
  const pid_t worker = rank1_once_generation0_is_written(pid, stopped);
  ASSERT_GT(worker, 0) << "no rank 1 among mpirun's children";
  const long on_disk = count_lines(stopped / "generations.csv");
  const std::optional<Ended> ended = signal_and_wait(worker, SIGSTOP, pid);
  ::kill(worker, SIGKILL);  // if mpirun left it behind
  if (!ended) FAIL() << "the job did not end within 60 s of stopping rank 1:\n" << slurp(log);
  const int raw = ended->raw;
  const double took = ended->seconds;
  const std::string output = slurp(log);
  ASSERT_TRUE(WIFEXITED(raw)) << output;
  EXPECT_NE(WEXITSTATUS(raw), 0) << output;
  // Caught waiting for its results or for it to take a message: one error either way.
  EXPECT_THAT(output, ::testing::HasSubstr("rank 1 has not answered for"));
  EXPECT_THAT(output, ::testing::HasSubstr("SWARMTUNE_MPI_TIMEOUT = 3 s"));
  EXPECT_GE(took, 2.5) << output;  // not before the time-out
  EXPECT_GE(count_lines(stopped / "generations.csv"), on_disk);
}

TEST_F(MpiCli, ATimeOutThatIsNotANumberInRangeIsRefusedNamingTheVariable) {
  for (const char* value : {"abc", "1", "nan", "1e9"}) {
    const std::string log = (dir_ / "bad.log").string();
    const pid_t pid = start_mpirun({"evaluate", protocol_, "--theta", "0.8", "--trials", "1"}, log,
                                   {std::string("SWARMTUNE_MPI_TIMEOUT=") + value});
    int raw = 0;
    ::waitpid(pid, &raw, 0);
    const std::string output = slurp(log);
    EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) != 0) << value << ": " << output;
    EXPECT_THAT(output, ::testing::HasSubstr(std::string("SWARMTUNE_MPI_TIMEOUT = '") + value +
                                             "': must be a number of seconds in [2, 604800]"))
        << value;
  }
}

// SIGTERM to rank 0 inside a generation: rank 0 cancels the chunks the workers hold, every rank
// answers, and the job ends at once with 143, the checkpoint before the generation kept.
TEST_F(MpiCli, SigtermToRankZeroInsideAGenerationCancelsTheWorkersChunksAndExits143) {
  const fs::path out = dir_ / "termed";
  const std::string log = (dir_ / "termed.log").string();
  // 8 × (400 + 400) paper-length runs in generation 0 (minutes): SIGTERM, sent half a second into
  // it, cannot miss it however loaded the machine; the job ends at the signal, so they cost nothing.
  const pid_t pid = start_mpirun({"evolve", "--population", "8", "--generations", "2", "--trials", "400",
                                  "--held-out-trials", "1", "--threads", "1", "--out", out.string()},
                                 log);
  ASSERT_GT(pid, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && slurp(log).find("generation 0 running") == std::string::npos)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  pid_t rank0 = 0;
  for (const auto& [p, rank] : ranks_of(pid))
    if (rank == 0) rank0 = p;
  ASSERT_GT(rank0, 0) << "no rank 0 among mpirun's children";
  const std::string checkpoint = slurp(out / "checkpoint.json");
  const std::optional<Ended> ended = signal_and_wait(rank0, SIGTERM, pid);
  if (!ended) FAIL() << "the job ran on for 60 s after SIGTERM:\n" << slurp(log);
  const int raw = ended->raw;
  const double seconds = ended->seconds;
  const std::string output = slurp(log);
  ASSERT_TRUE(WIFEXITED(raw)) << output;
  EXPECT_NE(WEXITSTATUS(raw), 0) << output;
  EXPECT_LT(seconds, 10.0) << output;
  EXPECT_THAT(output, ::testing::HasSubstr("generation 0 was stopped part-way and is run again"));
  EXPECT_EQ(slurp(out / "checkpoint.json"), checkpoint);
}

}  // namespace
