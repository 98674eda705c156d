#include "ga/optimisers/driver.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "sim/io.h"

extern char** environ;

namespace swarmtune::ga::driver {

namespace fs = std::filesystem;

namespace {

// The folders of earlier runs that ended without unwinding (SIGTERM, kill -9) are named by the pid
// that made them: each one whose process is gone is removed before a new one is made, so none is
// left for long, whatever ended its run.
void remove_orphans(const fs::path& tmp, std::string_view label) {
  const std::string prefix = fmt::format("swarmtune-{}-", label);
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(tmp, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with(prefix) || !entry.is_directory(ec)) continue;
    const std::string_view rest = std::string_view(name).substr(prefix.size());
    long pid = 0;
    const auto [end, error] = std::from_chars(rest.data(), rest.data() + rest.size(), pid);
    if (error != std::errc() || end == rest.data() || end == rest.data() + rest.size() || *end != '-' ||
        pid == ::getpid())
      continue;
    if (sim::process_gone(pid)) fs::remove_all(entry.path(), ec);
  }
}

}  // namespace

TempDir::TempDir(std::string_view label) {
  remove_orphans(fs::temp_directory_path(), label);
  std::string pattern = (fs::temp_directory_path() / fmt::format("swarmtune-{}-{}-XXXXXX", label, ::getpid())).string();
  if (::mkdtemp(pattern.data()) == nullptr)
    throw std::runtime_error(
        fmt::format("{}: cannot create a temporary folder {}: {}", label, pattern, std::strerror(errno)));
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void Fd::reset() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Child::~Child() {
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    wait();
  }
}

int Child::wait() {
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  return status;
}

bool LineReader::next(std::string& line) {
  for (;;) {
    const std::size_t newline = buffer_.find('\n');
    if (newline != std::string::npos) {
      line = buffer_.substr(0, newline);
      buffer_.erase(0, newline + 1);
      return true;
    }
    char chunk[4096];
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    buffer_.append(chunk, static_cast<std::size_t>(n));
  }
}

namespace {

// Moves `fd` to a number ≥ 10 (close-on-exec), so that the child's dup2 onto 0 and 3 never finds
// its source already sitting on a target.
Fd high_fd(std::string_view label, int fd) {
  const int moved = ::fcntl(fd, F_DUPFD_CLOEXEC, 10);
  const int saved = errno;
  ::close(fd);
  if (moved < 0) throw std::runtime_error(fmt::format("{}: fcntl: {}", label, std::strerror(saved)));
  return Fd(moved);
}

template <typename T>
T parse(std::string_view text, std::string_view line, std::string_view who) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc{} || end != text.data() + text.size())
    throw std::runtime_error(fmt::format("{} sent an unreadable line '{}'", who, line));
  return value;
}

}  // namespace

Spawned spawn(std::string_view label, const std::vector<std::string>& argv_text, const fs::path& log,
              std::string_view install) {
  std::string command;
  for (const std::string& a : argv_text) command += (command.empty() ? "" : " ") + a;
  int to[2], from[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, to) != 0)
    throw std::runtime_error(fmt::format("{}: cannot make a socket pair: {}", label, std::strerror(errno)));
  Fd ours_out = high_fd(label, to[0]), theirs_in = high_fd(label, to[1]);
  if (::pipe2(from, O_CLOEXEC) != 0)
    throw std::runtime_error(fmt::format("{}: cannot make a pipe: {}", label, std::strerror(errno)));
  Fd ours_in = high_fd(label, from[0]), theirs_out = high_fd(label, from[1]);
  const std::string log_path = log.string();

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, theirs_in.get(), 0);
  posix_spawn_file_actions_adddup2(&actions, theirs_out.get(), 3);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> argv;
  for (const std::string& a : argv_text) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = ::posix_spawnp(&pid, argv_text.front().c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0)
    throw std::runtime_error(
        fmt::format("{}: cannot start '{}': {} ({})", label, command, std::strerror(spawned), install));
  return Spawned{Child(pid), std::move(ours_out), std::move(ours_in), command};
}

void send_all(std::string_view label, int fd, std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::send(fd, text.data(), text.size(), MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw std::runtime_error(fmt::format("{}: cannot send to the driver: {}", label, std::strerror(errno)));
    text.remove_prefix(static_cast<std::size_t>(n));
  }
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  while (!line.empty()) {
    const std::size_t start = line.find_first_not_of(' ');
    if (start == std::string_view::npos) break;
    line.remove_prefix(start);
    const std::size_t end = std::min(line.find(' '), line.size());
    out.push_back(line.substr(0, end));
    line.remove_prefix(end);
  }
  return out;
}

long to_long(std::string_view text, std::string_view line, std::string_view who) {
  return parse<long>(text, line, who);
}
std::size_t to_size(std::string_view text, std::string_view line, std::string_view who) {
  return parse<std::size_t>(text, line, who);
}
double to_double(std::string_view text, std::string_view line, std::string_view who) {
  return parse<double>(text, line, who);
}

std::string tail(const fs::path& path, std::size_t count) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  std::string out;
  for (std::size_t i = lines.size() > count ? lines.size() - count : 0; i < lines.size(); ++i)
    out += (out.empty() ? "" : " | ") + lines[i];
  return out.empty() ? "(no output)" : out;
}

void write_text(std::string_view label, const fs::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out.flush()) throw std::runtime_error(fmt::format("{}: cannot write {}", label, path.string()));
}

std::string how_it_ended(int status) {
  return WIFEXITED(status)     ? fmt::format("exited with status {}", WEXITSTATUS(status))
         : WIFSIGNALED(status) ? fmt::format("was killed by signal {}", WTERMSIG(status))
                               : std::string("stopped");
}

}  // namespace swarmtune::ga::driver
