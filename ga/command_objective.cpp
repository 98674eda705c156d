#include "ga/command_objective.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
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

CommandRun run_command(const std::string& command_line, double timeout) {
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
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_adddup2(&actions, err[1], 2);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);  // its own group: a time-out kills it all
  posix_spawnattr_setpgroup(&attributes, 0);
  const char* argv[] = {"/bin/sh", "-c", command_line.c_str(), nullptr};
  pid_t pid = 0;
  const int spawned = ::posix_spawn(&pid, "/bin/sh", &actions, &attributes, const_cast<char* const*>(argv), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  ::close(out[1]);
  ::close(err[1]);
  if (spawned != 0) {
    ::close(out[0]);
    ::close(err[0]);
    r.error = fmt::format("cannot start /bin/sh: {}", std::strerror(spawned));
    return r;
  }
  std::string stdout_text, stderr_text;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  bool timed_out = false;
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  int open = 2;
  while (open > 0) {
    const double left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    const int ready = ::poll(fds, 2, static_cast<int>(std::ceil(std::min(left, 1.0) * 1000.0)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) break;
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char chunk[4096];
      const ssize_t n = ::read(fds[k].fd, chunk, sizeof chunk);
      if (n > 0) {
        keep_tail(k == 0 ? stdout_text : stderr_text, chunk, static_cast<std::size_t>(n), k == 0 ? kKeepOut : kKeepErr);
      } else if (n == 0 || (n < 0 && errno != EINTR)) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open;
      }
    }
  }
  if (timed_out) ::kill(-pid, SIGKILL);
  for (pollfd& f : fds)
    if (f.fd >= 0) ::close(f.fd);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) ::kill(-pid, SIGKILL);  // whatever of its group is left
  const std::string err_tail = one_line_tail(stderr_text);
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
      text += s.text.empty() ? fmt::format(" --{} {:.17g}", s.key, s.value) : fmt::format(" --{} {}", s.key, s.text);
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
