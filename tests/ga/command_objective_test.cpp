// Any program as the objective (ga/command_objective.h): what a run prints and how it ends become
// a fitness or a clear reason, a run past its time-out is killed promptly, and the seeds are the
// same for every candidate of a round (common random numbers), other across rounds and streams.

#include <fcntl.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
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

}  // namespace
}  // namespace swarmtune::ga
