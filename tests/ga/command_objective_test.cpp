// Any program as the objective (ga/command_objective.h): what a run prints and how it ends become
// a fitness or a clear reason, a run past its time-out is killed promptly, and the seeds are the
// same for every candidate of a round (common random numbers), other across rounds and streams.
// A run is over when its shell exits, whatever its pipes and children do, and leaves no process
// behind: at its deadline, after its answer, or at a stop (stop_program_runs).

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ga/command_objective.h"

namespace swarmtune::ga {
namespace {

using ::testing::HasSubstr;

TEST(CommandObjective, ARunsLastLineIsItsFitnessAndEveryFailureIsNamed) {
  const CommandRun ok = run_command("echo progress; echo '  0.25  '; echo", 5.0);
  ASSERT_TRUE(ok.ok) << ok.error;
  EXPECT_EQ(ok.value, 0.25);
  const CommandRun word = run_command("echo 0.5; echo done", 5.0);
  EXPECT_FALSE(word.ok);
  EXPECT_THAT(word.error, HasSubstr("its last line 'done' is not a finite number"));
  const CommandRun inf = run_command("echo inf", 5.0);
  EXPECT_FALSE(inf.ok);
  const CommandRun status = run_command("echo 0.5; echo 'no licence' >&2; exit 3", 5.0);
  EXPECT_FALSE(status.ok);
  EXPECT_THAT(status.error, HasSubstr("exit status 3; stderr: no licence"));
  const CommandRun silent = run_command("true", 5.0);
  EXPECT_THAT(silent.error, HasSubstr("printed nothing on stdout"));
  const CommandRun killed = run_command("kill -9 $$", 5.0);
  EXPECT_THAT(killed.error, HasSubstr("killed by signal 9"));
  // A run past its time-out is killed with its children (its process group), at once.
  const auto t0 = std::chrono::steady_clock::now();
  const CommandRun slow = run_command("sleep 30 & sleep 30; echo 1", 0.3);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(slow.ok);
  EXPECT_THAT(slow.error, HasSubstr("timed out after 0.3 s"));
  EXPECT_LT(took, 5.0);
}

// `sh -c 'echo $2' x` prints its 2nd argument: the seed after --seed, for a candidate with no
// parameters (a program gets exactly its space's parameters, here none, then --seed).
TEST(CommandObjective, SeedsAreCommonToARoundsCandidatesAndDifferAcrossRoundsAndStreams) {
  CommandObjective c;
  c.command = "sh -c 'echo $2' x";
  c.trials = 3;
  c.seed = 9;
  const Objective training = command_objective(c);
  const std::vector<fitness::Candidate> two = {{0.2, 10.0, {}}, {0.9, 5000.0, {}}};
  const std::vector<fitness::Evaluation> a = training(two, 0);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_TRUE(a[0].valid) << a[0].error;
  EXPECT_EQ(a[0].overall.fitness, a[1].overall.fitness);  // the same three seeds
  EXPECT_EQ(a[0].simulations, 3);
  EXPECT_EQ(a[0].overall.trials, 3);
  EXPECT_GT(a[0].overall.ci_high, a[0].overall.ci_low);                  // three different seeds: a spread
  EXPECT_EQ(training(two, 0)[0].overall.fitness, a[0].overall.fitness);  // deterministic
  EXPECT_NE(training(two, 1)[0].overall.fitness, a[0].overall.fitness);
  c.purpose = sim::Stream::held_out;
  EXPECT_NE(command_objective(c)(two, 0)[0].overall.fitness, a[0].overall.fitness);
  // The space's parameters are passed by name, and only they: $2 is now the value of --gain.
  c.purpose = sim::Stream::trial;
  c.trials = 1;
  const std::vector<fitness::Candidate> named = {{0.2, 10.0, {{"gain", 2.5}}}};
  EXPECT_EQ(command_objective(c)(named, 0)[0].overall.fitness, 2.5);
}

// With file descriptors for one pipe but not two, run_command says so and leaves none open: the
// soft descriptor limit is lowered to just above the second free slot, then restored.
std::vector<int> open_descriptors() {
  std::vector<int> fds;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd"))
    fds.push_back(std::stoi(entry.path().filename().string()));
  return fds;  // the iterator's own descriptor included, closed again by now
}

// The sanitizers' own checks open pipes too (UBSan's vptr check probes memory through one), so
// under them a descriptor limit this low breaks the sanitizer, not the code: the test runs in the
// plain build (the README's test command, CI's first stage) only.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SWARMTUNE_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(undefined_behavior_sanitizer)
#define SWARMTUNE_SANITIZED 1
#endif
#endif

TEST(CommandObjective, APipeThatCannotBeMadeIsAnErrorAndLeaksNoDescriptor) {
#ifdef SWARMTUNE_SANITIZED
  GTEST_SKIP() << "under a sanitizer, whose own checks need descriptors the test takes away";
#endif
  std::vector<int> fds = open_descriptors();
  // Only the descriptors still open (the iterator's is closed by now).
  std::erase_if(fds, [](int fd) { return ::fcntl(fd, F_GETFD) == -1; });
  std::sort(fds.begin(), fds.end());
  int limit = 0, free_slots = 0;
  for (int fd = 0; free_slots < 2; ++fd, limit = fd)
    if (!std::binary_search(fds.begin(), fds.end(), fd)) ++free_slots;
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &saved), 0);
  rlimit low = saved;
  low.rlim_cur = static_cast<rlim_t>(limit);  // two free slots below it: one pipe, not two
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &low), 0);
  const CommandRun r = run_command("echo 1", 5.0);
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &saved), 0);
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.error, HasSubstr("cannot make a pipe"));
  std::vector<int> after = open_descriptors();
  std::erase_if(after, [](int fd) { return ::fcntl(fd, F_GETFD) == -1; });
  std::sort(after.begin(), after.end());
  EXPECT_EQ(after, fds) << "a descriptor was left open";
}

// irace's instances of a program (compare --optimisers irace): instance k is one run with the seed
// of run k of round 0, so the first `trials` instances average to a round-0 evaluation.
TEST(CommandObjective, InstanceKIsRunKOfRoundZero) {
  CommandObjective c;
  c.command = "sh -c 'echo $2' x";
  c.trials = 3;
  c.seed = 9;
  const std::vector<fitness::Candidate> two = {{0.2, 10.0, {}}, {0.9, 5000.0, {}}};
  const double round_zero = command_objective(c)(two, 0)[0].overall.fitness;
  const InstanceObjective instances = command_instance_objective(c);
  double sum = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::vector<fitness::Evaluation> e = instances(two, k);
    ASSERT_EQ(e.size(), 2u);
    EXPECT_EQ(e[0].simulations, 1);  // one run, whatever c.trials says
    EXPECT_EQ(e[0].overall.fitness, e[1].overall.fitness);
    EXPECT_EQ(e[0].overall.fitness,
              static_cast<double>(sim::derive_seed(9, {sim::stream_id(sim::Stream::trial), 0, k})));
    sum += e[0].overall.fitness;
  }
  EXPECT_DOUBLE_EQ(sum / 3.0, round_zero);
  EXPECT_THROW(instances(two, kProgramInstances), std::out_of_range);
}

TEST(CommandObjective, AFailingRunMakesTheEvaluationInvalidNamingTheRunAndSeed) {
  CommandObjective c;
  c.command = "sh -c 'echo broken >&2; exit 4' x";
  c.trials = 2;
  const std::vector<fitness::Evaluation> e = command_objective(c)(std::vector<fitness::Candidate>{{0.5, 100.0, {}}}, 0);
  EXPECT_FALSE(e[0].valid);
  EXPECT_THAT(e[0].error, HasSubstr("run 1 of 2 (seed "));
  EXPECT_THAT(e[0].error, HasSubstr("exit status 4; stderr: broken"));
  EXPECT_EQ(e[0].overall.fitness, 0.0);
  c.trials = 0;
  EXPECT_THROW(command_objective(c), std::invalid_argument);
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A file of this test's own, removed first.
std::string scratch(const std::string& name) {
  const std::string path = ::testing::TempDir() + "command_objective_" + std::to_string(::getpid()) + "_" + name;
  std::filesystem::remove(path);
  return path;
}

// The number a program wrote as a line into `path` (its shell's $$, which is its process group,
// or a $!), once the line is complete: up to `patience` s, then 0.
pid_t pid_in(const std::string& path, double patience = 10.0) {
  for (const auto t0 = Clock::now();; std::this_thread::sleep_for(std::chrono::milliseconds(5))) {
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!text.empty() && text.back() == '\n') return static_cast<pid_t>(std::stol(text));
    if (seconds_since(t0) >= patience) return 0;
  }
}

// Whether a process is alive (a zombie is not: it has ended, and waits only for its parent,
// which for an orphan is whatever reaps them here).
bool alive(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t name_end = stat.rfind(')');  // "pid (name) state ...": the name may hold anything
  return name_end != std::string::npos && name_end + 2 < stat.size() && stat[name_end + 2] != 'Z';
}

// The live processes of process group `group`, from /proc: "pid (name) state ppid pgrp ...".
std::vector<pid_t> live_members(pid_t group) {
  std::vector<pid_t> members;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t name_end = stat.rfind(')');
    if (name_end == std::string::npos) continue;
    std::istringstream rest(stat.substr(name_end + 1));
    char state = 0;
    long ppid = 0, pgrp = 0;
    if (rest >> state >> ppid >> pgrp && pgrp == group && state != 'Z') members.push_back(std::stoi(name));
  }
  return members;
}

// SIGKILL is delivered when the process next runs: give it (generously) the time to die.
bool group_gone(pid_t group, double patience = 5.0) {
  const auto t0 = Clock::now();
  while (!live_members(group).empty()) {
    if (seconds_since(t0) > patience) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

bool process_gone(pid_t pid, double patience = 5.0) {
  const auto t0 = Clock::now();
  while (alive(pid)) {
    if (seconds_since(t0) > patience) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// A program that closes its stdout and stderr and then sleeps has nothing left to read: the wait
// for its exit must still end at the deadline (it once had none, and a 1000 s sleep held the
// call and outlived it).
TEST(CommandObjective, AProgramThatClosesItsPipesIsStillKilledAtItsDeadline) {
  const std::string group_file = scratch("closes_pipes");
  const auto t0 = Clock::now();
  const CommandRun r = run_command("exec >/dev/null 2>&1; echo $$ > " + group_file + "; sleep 1000", 0.5);
  const double took = seconds_since(t0);
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.error, HasSubstr("timed out after 0.5 s"));
  EXPECT_LT(took, 3.0) << "the run was not ended at its deadline";
  const pid_t group = pid_in(group_file, 0.0);
  ASSERT_GT(group, 0) << "the program did not write its group";
  EXPECT_TRUE(group_gone(group)) << "the program's process group outlived the run";
  std::filesystem::remove(group_file);
}

// A program that prints its answer and exits has answered, even if a background child it left
// keeps stdout open (the answer was once lost to the time-out, waiting for that pipe to close);
// and the child does not outlive the run.
TEST(CommandObjective, AnAnswerIsReadWhenTheProgramExitsAndItsBackgroundChildIsKilled) {
  const std::string group_file = scratch("answer_group"), child_file = scratch("answer_child");
  const auto t0 = Clock::now();
  const CommandRun r =
      run_command("echo $$ > " + group_file + "; (sleep 30 & echo $! > " + child_file + "); echo 0.5", 20.0);
  const double took = seconds_since(t0);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.value, 0.5);
  EXPECT_LT(took, 3.0) << "the run waited for the background child";
  const pid_t group = pid_in(group_file, 0.0), child = pid_in(child_file, 0.0);
  ASSERT_GT(group, 0);
  ASSERT_GT(child, 0);
  EXPECT_TRUE(process_gone(child)) << "the background child outlived the run";
  EXPECT_TRUE(group_gone(group)) << "the program's process group outlived the run";
  std::filesystem::remove(group_file);
  std::filesystem::remove(child_file);
}

// Undoes a test's stop_program_runs() however the test ends (the stop is for the whole process).
struct ResumeRunsAfter {
  ~ResumeRunsAfter() { resume_program_runs(); }
};

// A stop (SIGTERM to evolve) kills a run in flight with its group at once, and the call throws
// fitness::Stopped; after it no run starts, and an objective throws Stopped as the evaluator does.
TEST(CommandObjective, AStopKillsTheRunsInFlightAndStartsNoMore) {
  const ResumeRunsAfter resume;
  const std::string group_file = scratch("stopped_group"), never_file = scratch("never_started");
  bool threw_stopped = false;
  std::string other;
  Clock::time_point ended;
  std::thread run([&] {
    try {
      const CommandRun r = run_command("echo $$ > " + group_file + "; sleep 1000 & sleep 1000", 600.0);
      other = "returned: " + (r.ok ? std::string("ok") : r.error);
    } catch (const fitness::Stopped&) {
      threw_stopped = true;
    } catch (const std::exception& e) {
      other = e.what();
    }
    ended = Clock::now();
  });
  const pid_t group = pid_in(group_file);  // the run is under way (or 10 s went by)
  const auto stopped_at = Clock::now();
  stop_program_runs();
  run.join();
  EXPECT_TRUE(program_runs_stopped());
  ASSERT_GT(group, 0) << "the program did not start";
  EXPECT_TRUE(threw_stopped) << other;
  EXPECT_LT(std::chrono::duration<double>(ended - stopped_at).count(), 5.0) << "the run went on after the stop";
  EXPECT_TRUE(group_gone(group)) << "the stopped run's process group lives on";
  // No new run starts.
  EXPECT_THROW(run_command("echo started > " + never_file + "; echo 1", 5.0), fitness::Stopped);
  CommandObjective c;
  c.command = "echo started > " + never_file + "; echo 1; true";
  c.trials = 2;
  const std::vector<fitness::Candidate> two = {{0.2, 10.0, {}}, {0.9, 5000.0, {}}};
  EXPECT_THROW(command_objective(c)(two, 0), fitness::Stopped);
  EXPECT_FALSE(std::filesystem::exists(never_file)) << "a run started after the stop";
  resume_program_runs();
  const CommandRun after = run_command("echo 0.75", 5.0);
  EXPECT_TRUE(after.ok) << after.error;
  std::filesystem::remove(group_file);
}

// Where SIGTERM has its default action (refine, compare), it still ends the process by the
// signal, and the program runs' groups go first: none outlives swarmtune. In a child process
// (forked: the default death-test style, so it writes to this process's scratch file), which
// sends itself SIGTERM while a run sleeps.
TEST(CommandObjectiveDeathTest, SigtermWithTheDefaultActionKillsTheRunsGroupsAndEndsTheProcess) {
  const std::string group_file = scratch("sigterm_group");
  EXPECT_EXIT(
      {
        std::thread run([&] { run_command("echo $$ > " + group_file + "; sleep 1000 & sleep 1000", 600.0); });
        if (pid_in(group_file) == 0) std::_Exit(3);  // the program did not start
        ::kill(::getpid(), SIGTERM);
        run.join();
        std::exit(0);  // not reached once the signal ended the process
      },
      ::testing::KilledBySignal(SIGTERM), "");
  const pid_t group = pid_in(group_file, 0.0);
  ASSERT_GT(group, 0) << "the program did not start";
  EXPECT_TRUE(group_gone(group)) << "the program's process group outlived the process";
  std::filesystem::remove(group_file);
}
}  // namespace
}  // namespace swarmtune::ga
