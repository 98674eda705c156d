#include "ga/command_objective.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

#include "fitness/cluster.h"
#include "ga/run.h"
#include "sim/io.h"

extern char** environ;

namespace swarmtune::ga {
namespace {

constexpr std::size_t kKeepOut = 64 * 1024;  // the last bytes of stdout kept (the last line is the answer)
constexpr std::size_t kKeepErr = 2 * 1024;   // and of stderr (for the message)

void keep_tail(std::string& text, const char* data, std::size_t n, std::size_t keep) {
  text.append(data, n);
  if (text.size() > keep) text.erase(0, text.size() - keep);
}

// The last non-empty line, without the blanks around it.
std::string last_line(const std::string& out) {
  const std::size_t end = out.find_last_not_of(" \t\r\n");
  if (end == std::string::npos) return {};
  const std::size_t newline = out.find_last_of('\n', end);
  const std::size_t start = out.find_first_not_of(" \t", newline == std::string::npos ? 0 : newline + 1);
  return out.substr(start, end + 1 - start);
}

std::string one_line_tail(const std::string& err) {
  std::string t = sim::one_line(err);
  const std::size_t start = t.find_first_not_of(' ');
  t = start == std::string::npos ? "" : t.substr(start, t.find_last_not_of(' ') - start + 1);
  if (t.size() > 300) t = "..." + t.substr(t.size() - 300);
  return t;
}

}  // namespace

void validate(const CommandObjective& c) {
  if (c.command.empty()) throw std::invalid_argument("--objective-command = '': give the program to run");
  if (c.trials < 1 || c.trials > 10000)
    throw std::invalid_argument(
        fmt::format("--objective-trials = {}: must be in [1, 10000] runs per evaluation", c.trials));
  if (!std::isfinite(c.timeout) || c.timeout < 0.01 || c.timeout > 604800.0)
    throw std::invalid_argument(
        fmt::format("--objective-timeout = {}: must be a finite number of seconds in [0.01, 604800]", c.timeout));
  if (c.threads < 0 || c.threads > 4096)
    throw std::invalid_argument(fmt::format("threads = {}: must be in [0, 4096]", c.threads));
}

namespace {

using Clock = std::chrono::steady_clock;

// The process groups of the runs in flight, for stop_program_runs() and for the signal guard
// below, which run in a signal handler: so fixed slots of lock-free atomics (0 = free), no
// allocation, no lock. A run lists its group once it has started and takes it off after killing
// it, before its leader is reaped, so a listed id is never one the system could have given to
// another group (a stop that read it just before the run took it off kills a dead group: the id
// comes back only after the system's pids have gone round). More runs at once than slots
// (threads are at most 4096) go unlisted.
//
// A slot is claimed (kSpawning) before the shell is started and holds its group from the moment
// posix_spawn returns, with SIGINT and SIGTERM blocked in the starting thread meanwhile: a kill
// that meets a claimed slot waits the few microseconds until the group is there. Listing after
// the start instead let a signal that came between the two end the process with a group nobody
// had listed, which then outlived it.
constexpr std::size_t kGroupSlots = 4096;
constexpr pid_t kSpawning = -1;
std::atomic<pid_t> g_groups[kGroupSlots];
std::atomic<bool> g_stopped{false};
static_assert(std::atomic<pid_t>::is_always_lock_free && std::atomic<bool>::is_always_lock_free);

void kill_listed_groups() noexcept {
  for (std::atomic<pid_t>& slot : g_groups) {
    pid_t group = slot.load();
    // Claimed by a thread that is starting a shell: it cannot be this thread (it blocks the
    // signals whose handlers come here, and a stop from code is not made while starting).
    while (group == kSpawning) group = slot.load();
    if (group > 0) ::kill(-group, SIGKILL);
  }
}

// A claimed slot, or nullptr when all are taken (the run goes unlisted).
std::atomic<pid_t>* claim_slot() noexcept {
  for (std::atomic<pid_t>& candidate : g_groups) {
    pid_t vacant = 0;
    if (candidate.compare_exchange_strong(vacant, kSpawning)) return &candidate;
  }
  return nullptr;
}

// SIGINT and SIGTERM blocked in this thread while it lives, as they were before.
class SignalsBlocked {
 public:
  SignalsBlocked() {
    sigset_t both;
    sigemptyset(&both);
    sigaddset(&both, SIGINT);
    sigaddset(&both, SIGTERM);
    ::pthread_sigmask(SIG_BLOCK, &both, &before_);
  }
  SignalsBlocked(const SignalsBlocked&) = delete;
  SignalsBlocked& operator=(const SignalsBlocked&) = delete;
  ~SignalsBlocked() { ::pthread_sigmask(SIG_SETMASK, &before_, nullptr); }
  const sigset_t& before() const { return before_; }

 private:
  sigset_t before_{};
};

// SIGINT or SIGTERM where the process leaves them their default action (refine, compare, an MPI
// worker): the process would end and the runs' groups, not in its own, would live on. So the
// guard kills them first; SA_RESETHAND has made the action the default again, and the signal,
// raised again, ends the process as it would have ended.
extern "C" void kill_runs_then_end(int signal) {
  kill_listed_groups();
  ::raise(signal);
}

void guard_default_signals() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (const int signal : {SIGINT, SIGTERM}) {
      struct sigaction current {};
      if (::sigaction(signal, nullptr, &current) != 0 || (current.sa_flags & SA_SIGINFO) != 0 ||
          current.sa_handler != SIG_DFL)
        continue;  // ignored, or someone's handler (evolve's calls stop_program_runs)
      struct sigaction guard {};
      guard.sa_handler = kill_runs_then_end;
      sigemptyset(&guard.sa_mask);
      guard.sa_flags = static_cast<int>(SA_RESETHAND);  // an unsigned constant (bit 31)
      ::sigaction(signal, &guard, nullptr);
    }
  });
}

// A pipe's read end, closed when it goes.
struct ReadEnd {
  int fd = -1;
  ReadEnd() = default;
  ReadEnd(const ReadEnd&) = delete;
  ReadEnd& operator=(const ReadEnd&) = delete;
  ~ReadEnd() { close(); }
  void close() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
};

// Reads what `end` holds now, without waiting (the descriptor is non-blocking), at most `limit`
// bytes, keeping the last `keep` of `text`; closes it at end of file or on an error.
void read_available(ReadEnd& end, std::string& text, std::size_t keep) {
  constexpr std::size_t kLimit = 1024 * 1024;  // bytes per call: a writer that never stops cannot hold the loop
  char chunk[4096];
  for (std::size_t taken = 0; end.fd >= 0 && taken < kLimit;) {
    const ssize_t n = ::read(end.fd, chunk, sizeof chunk);
    if (n > 0) {
      keep_tail(text, chunk, static_cast<std::size_t>(n), keep);
      taken += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      return;  // nothing more for now
    } else {
      end.close();  // end of file (every writer gone), or an error
    }
  }
}

// A started run: its shell (the direct child, its group's leader) and the group. Whatever
// happens, the group is killed and the shell reaped before it goes.
class RunningGroup {
 public:
  // `slot`: the one claimed for it before the start (claim_slot), which now lists the group; or
  // nullptr when none was free.
  RunningGroup(pid_t pid, std::atomic<pid_t>* slot) : pid_(pid), slot_(slot) {
    if (slot_ != nullptr) slot_->store(pid);
  }
  RunningGroup(const RunningGroup&) = delete;
  RunningGroup& operator=(const RunningGroup&) = delete;
  ~RunningGroup() {
    kill_group();
    reap();
  }

  // Whether the shell has exited (or been killed). It is left unreaped, so its id, the group's,
  // stays taken and kill_group() cannot reach another group.
  bool exited() const {
    siginfo_t info{};
    while (::waitid(P_PID, static_cast<id_t>(pid_), &info, WEXITED | WNOHANG | WNOWAIT) != 0)
      if (errno != EINTR) return true;  // not waitable: nothing left to wait for
    return info.si_pid == pid_;
  }

  // SIGKILL to every process of the group (none escapes that: no grace, no handler), then off
  // the list.
  void kill_group() {
    if (!killed_) ::kill(-pid_, SIGKILL);
    killed_ = true;
    if (slot_ != nullptr) slot_->store(0);
    slot_ = nullptr;
  }

  // The shell's wait status, once it has ended (after kill_group, at once).
  int reap() {
    if (!reaped_)
      while (::waitpid(pid_, &status_, 0) < 0 && errno == EINTR) {
      }
    reaped_ = true;
    return status_;
  }

 private:
  pid_t pid_;
  std::atomic<pid_t>* slot_ = nullptr;
  bool killed_ = false, reaped_ = false;
  int status_ = 0;
};

}  // namespace

void stop_program_runs() noexcept {
  g_stopped.store(true);  // before the kills: a run that sees its shell killed sees the stop
  kill_listed_groups();
}

bool program_runs_stopped() noexcept { return g_stopped.load(); }

void resume_program_runs() noexcept { g_stopped.store(false); }

// A run ends when its shell exits, at its deadline, or at a stop; its group is killed then in
// every case. The pipes are read as the shell runs, never waited on to close: a background child
// may hold them open long after the shell has answered.
CommandRun run_command(const std::string& command_line, double timeout) {
  guard_default_signals();
  if (program_runs_stopped()) throw fitness::Stopped();  // no run starts after a stop
  CommandRun r;
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) {
    r.error = fmt::format("cannot make a pipe: {}", std::strerror(errno));
    return r;
  }
  if (::pipe2(err, O_CLOEXEC) != 0) {
    r.error = fmt::format("cannot make a pipe: {}", std::strerror(errno));
    ::close(out[0]);  // the first pipe is made: not left open
    ::close(out[1]);
    return r;
  }
  ReadEnd ends[2];
  ends[0].fd = out[0];
  ends[1].fd = err[0];
  for (const ReadEnd& end : ends)  // our ends only: the program's stay blocking
    ::fcntl(end.fd, F_SETFL, ::fcntl(end.fd, F_GETFL) | O_NONBLOCK);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err[1], 2);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setpgroup(&attributes, 0);
  const char* argv[] = {"/bin/sh", "-c", command_line.c_str(), nullptr};
  pid_t pid = 0;
  std::optional<RunningGroup> run;
  int spawned = 0;
  {
    // The shell starts with the mask this thread had before, not with the two signals blocked.
    const SignalsBlocked blocked;
    posix_spawnattr_setsigmask(&attributes, &blocked.before());
    // Its own group (killed as one), with that mask.
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK);
    std::atomic<pid_t>* slot = claim_slot();
    spawned = ::posix_spawn(&pid, "/bin/sh", &actions, &attributes, const_cast<char* const*>(argv), environ);
    if (spawned == 0) {
      run.emplace(pid, slot);  // listed before a signal can reach this thread
    } else if (slot != nullptr) {
      slot->store(0);
    }
  }
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  ::close(out[1]);
  ::close(err[1]);
  if (spawned != 0) {
    r.error = fmt::format("cannot start /bin/sh: {}", std::strerror(spawned));
    return r;
  }
  std::string texts[2];  // stdout's tail, stderr's
  const std::size_t keep[2] = {kKeepOut, kKeepErr};
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout));
  bool timed_out = false;
  // The shell's exit has no descriptor to poll, so the wait is in periods: 1 ms after anything
  // happened, doubled while nothing does, up to 50 ms (how late a stop or a background child's
  // held pipe is noticed, at most).
  constexpr int kLongestPeriodMs = 50;
  int period_ms = 1;
  while (!program_runs_stopped() && !run->exited()) {
    const double left = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd fds[2];
    int which[2];
    nfds_t n = 0;
    for (int k = 0; k < 2; ++k)
      if (ends[k].fd >= 0) {
        fds[n] = {ends[k].fd, POLLIN, 0};
        which[n++] = k;
      }
    const int wait_ms = static_cast<int>(std::min<double>(period_ms, std::ceil(left * 1000.0)));
    const int ready = ::poll(fds, n, wait_ms);
    if (ready > 0) {
      for (nfds_t i = 0; i < n; ++i)
        if (fds[i].revents != 0) read_available(ends[which[i]], texts[which[i]], keep[which[i]]);
      period_ms = 1;
    } else {
      period_ms = std::min(2 * period_ms, kLongestPeriodMs);
    }
  }
  // The run is over: its group goes with it (the program itself at the deadline or a stop;
  // whatever it left running once it has exited). Then what it printed by its exit, as far as it
  // is there now: a writer that escaped the group is not waited for.
  run->kill_group();
  if (program_runs_stopped()) throw fitness::Stopped();  // the shell reaped, the pipes closed on the way out
  if (!timed_out)
    for (int k = 0; k < 2; ++k) read_available(ends[k], texts[k], keep[k]);
  for (ReadEnd& end : ends) end.close();
  const int status = run->reap();
  const std::string& stdout_text = texts[0];
  const std::string err_tail = one_line_tail(texts[1]);
  const auto with_err = [&](std::string what) { return err_tail.empty() ? what : what + "; stderr: " + err_tail; };
  if (timed_out) {
    r.error = with_err(fmt::format("timed out after {} s (killed)", timeout));
  } else if (WIFSIGNALED(status)) {
    r.error = with_err(fmt::format("killed by signal {}", WTERMSIG(status)));
  } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    r.error = with_err(fmt::format("exit status {}", WIFEXITED(status) ? WEXITSTATUS(status) : -1));
  } else {
    const std::string line = last_line(stdout_text);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(line.data(), line.data() + line.size(), value);
    if (line.empty()) {
      r.error = with_err("printed nothing on stdout (the fitness must be its last line)");
    } else if (ec != std::errc{} || end != line.data() + line.size() || !std::isfinite(value)) {
      r.error = with_err(fmt::format("its last line '{}' is not a finite number (the fitness)",
                                     line.size() > 80 ? line.substr(0, 80) + "..." : line));
    } else {
      r.ok = true;
      r.value = value;
    }
  }
  return r;
}

namespace {

// The seeds of runs [first, first + runs) of round `round`: the same for every candidate.
std::vector<std::uint64_t> run_seeds(const CommandObjective& c, std::uint64_t round, std::size_t first,
                                     std::size_t runs) {
  std::vector<std::uint64_t> seeds(runs);
  for (std::size_t k = 0; k < runs; ++k)
    seeds[k] = sim::derive_seed(c.seed, {sim::stream_id(c.purpose), round, first + k});
  return seeds;
}

// Run k of candidate i, for every candidate and seed: job k · candidates + i (trial-major).
class CommandJobs final : public fitness::Jobs {
 public:
  CommandJobs(const CommandObjective& c, std::span<const fitness::Candidate> candidates,
              std::vector<std::uint64_t> seeds)
      : c_(c), candidates_(candidates.begin(), candidates.end()), seeds_(std::move(seeds)) {}

  std::size_t jobs() const override { return candidates_.size() * seeds_.size(); }

  void run_range(std::size_t first, std::span<fitness::JobResult> out, int threads,
                 const std::function<bool()>& stop) const override {
    fitness::run_units(
        out.size(), threads, stop,
        [&](std::size_t k) {
          const std::size_t j = first + k;
          const CommandRun r =
              run_command(line(candidates_[j % candidates_.size()], seeds_[j / candidates_.size()]), c_.timeout);
          out[k].value = r.value;
          out[k].error = r.ok ? std::string() : r.error;
        },
        [&](std::size_t k) { out[k].error = "stopped before it ran"; });
  }

 private:
  // One run's command line: exactly the space's parameters by name (values %.17g, a categorical's
  // choice as declared), then the seed.
  std::string line(const fitness::Candidate& x, std::uint64_t seed) const {
    std::string text = c_.command;
    for (const fitness::Setting& s : x.extra)
      // A choice in single quotes, so the shell passes it as one word whatever it holds (a
      // choice never holds a quote: ga/config.cpp refuses one).
      text += s.text.empty() ? fmt::format(" --{} {:.17g}", s.key, s.value) : fmt::format(" --{} '{}'", s.key, s.text);
    return text + fmt::format(" --seed {}", seed);
  }

  CommandObjective c_;
  std::vector<fitness::Candidate> candidates_;
  std::vector<std::uint64_t> seeds_;
};

// Every candidate run once per seed, in parallel (over the MPI ranks when c has a distributor and
// the seeds are round `round`'s first runs, which a worker can make again); candidate i's
// evaluation is the mean of its runs.
std::vector<fitness::Evaluation> run_candidates(const CommandObjective& c,
                                                std::span<const fitness::Candidate> candidates,
                                                const std::vector<std::uint64_t>& seeds, std::uint64_t round,
                                                bool distribute) {
  const std::size_t runs = seeds.size();
  const CommandJobs jobs(c, candidates, seeds);
  std::vector<fitness::JobResult> results;
  if (distribute && c.distributor != nullptr && jobs.jobs() > 0) {
    const std::string engine = fitness::kProgramJobs;
    const std::string objective = program_toml({c.command, static_cast<int>(runs), c.timeout});
    const std::function<bool()> no_stop;
    const fitness::Distributor::Batch batch{engine, objective, candidates, c.seed,
                                            round,  c.purpose, c.threads,  no_stop};
    results = c.distributor->run(batch, jobs);
  } else {
    results.resize(jobs.jobs());
    jobs.run_range(0, results, c.threads, {});
  }
  std::vector<fitness::Evaluation> out(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    fitness::Evaluation& e = out[i];
    e.candidate = candidates[i];
    e.simulations = static_cast<long>(runs);
    double sum = 0.0, sum2 = 0.0;
    for (std::size_t k = 0; k < runs; ++k) {
      const fitness::JobResult& r = results[k * candidates.size() + i];
      if (!r.error.empty() && e.valid) {
        e.valid = false;
        e.error = fmt::format("run {} of {} (seed {}): {}", k + 1, runs, seeds[k], r.error);
      }
      sum += r.value;
      sum2 += r.value * r.value;
    }
    const double n = static_cast<double>(runs);
    const double mean = sum / n;
    // Finite values whose sum overflows (1e308 twice) have no finite mean to rank by: say so.
    if (e.valid && !std::isfinite(mean)) {
      e.valid = false;
      e.error =
          fmt::format("the mean of its {} runs' values is not a finite number (values near ±1.8e308 overflow)", runs);
    }
    const double sd = runs > 1 ? std::sqrt(std::max(0.0, (sum2 - n * mean * mean) / (n - 1.0))) : 0.0;
    e.overall.fitness = e.valid ? mean : 0.0;
    e.overall.ci_low = e.valid ? mean - 1.96 * sd / std::sqrt(n) : 0.0;
    e.overall.ci_high = e.valid ? mean + 1.96 * sd / std::sqrt(n) : 0.0;
    e.overall.trials = static_cast<int>(runs);
  }
  return out;
}

}  // namespace

std::unique_ptr<fitness::Jobs> command_jobs(const CommandObjective& c, std::span<const fitness::Candidate> candidates,
                                            std::uint64_t round) {
  validate(c);
  return std::make_unique<CommandJobs>(c, candidates, run_seeds(c, round, 0, static_cast<std::size_t>(c.trials)));
}

Objective command_objective(const CommandObjective& c) {
  validate(c);
  return [c](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    return run_candidates(c, candidates, run_seeds(c, round, 0, static_cast<std::size_t>(c.trials)), round,
                          /*distribute=*/true);
  };
}

InstanceObjective command_instance_objective(const CommandObjective& c) {
  validate(c);
  return [c](std::span<const fitness::Candidate> candidates, std::size_t instance) {
    if (instance >= kProgramInstances)
      throw std::out_of_range(
          fmt::format("instance {}: a program has {} (0 to {})", instance, kProgramInstances, kProgramInstances - 1));
    return run_candidates(c, candidates, run_seeds(c, 0, instance, 1), 0, /*distribute=*/false);
  };
}

}  // namespace swarmtune::ga
