// Support for the end-to-end tests of the `swarmtune` binary: run it with arguments and collect
// what it printed and its exit code, read a file whole, split text into lines, and a temporary
// directory per test. SWARMTUNE_BINARY (the binary's path) is defined for every test target by
// swarmtune_test() in tests/CMakeLists.txt.

#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sim/io.h"

#ifndef SWARMTUNE_BINARY
#error "SWARMTUNE_BINARY must be defined (tests/CMakeLists.txt: swarmtune_test)"
#endif

namespace swarmtune::test {

struct Result {
  int status = -1;     // exit code, -1 if the binary could not be started or was killed by a signal
  std::string output;  // stdout and stderr together
};

// Runs `command 2>&1` through the shell: its exit code (-1 if it did not exit) and what it printed.
inline Result shell(const std::string& command) {
  Result r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

// Runs `'SWARMTUNE_BINARY' args 2>&1` through the shell; `args` is spliced in as written, so quote
// paths in it.
inline Result run(const std::string& args) { return shell(std::string("'") + SWARMTUNE_BINARY + "' " + args); }

// Whether the binary has been built (targets that do not depend on it skip without it).
inline bool have_binary() { return std::filesystem::exists(SWARMTUNE_BINARY); }

// The file's bytes; empty if it cannot be read.
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// sim::csv_fields as strings: the cells of a CSV row, an empty last cell kept ("a,b," has three).
inline std::vector<std::string> csv_cells(const std::string& row) {
  const std::vector<std::string_view> fields = swarmtune::sim::csv_fields(row);
  return {fields.begin(), fields.end()};
}

// The lines of `text`, without their '\n'.
inline std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// generations.csv without its last column (wall_seconds), the only one that may differ between
// two runs of the same configuration.
inline std::string without_wall(const std::string& csv) {
  std::string out;
  for (const std::string& line : lines(csv)) {
    out.append(line, 0, line.rfind(','));
    out += '\n';
  }
  return out;
}

// <temp>/<prefix><current test's name>_<pid>, emptied and created on construction, removed with
// everything in it on destruction. Construct it while a test runs (in SetUp or the test body).
class TempDir {
 public:
  explicit TempDir(const std::string& prefix) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            (prefix + (info ? info->name() : "none") + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A fixture with a fresh TempDir per test in dir_ (empty before SetUp and after TearDown). A
// derived SetUp that skips before calling TempDirTest::SetUp() creates no directory.
class TempDirTest : public ::testing::Test {
 protected:
  explicit TempDirTest(std::string prefix) : prefix_(std::move(prefix)) {}
  void SetUp() override {
    tmp_.emplace(prefix_);
    dir_ = tmp_->path();
  }
  void TearDown() override {
    tmp_.reset();
    dir_.clear();
  }

  std::filesystem::path dir_;
  std::string dir(const std::string& name) const { return (dir_ / name).string(); }  // a path inside it

 private:
  std::string prefix_;
  std::optional<TempDir> tmp_;
};

// Starts `SWARMTUNE_BINARY args...` in the background with stdout and stderr into `log`;
// returns its pid (< 0 if fork failed).
inline pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ::dup2(fd, 1);
  ::dup2(fd, 2);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(SWARMTUNE_BINARY));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(SWARMTUNE_BINARY, argv.data());
  ::_exit(127);
}

// Polls `ready` every 20 ms for up to `timeout`, then sends `signal` to `pid` and waits for it.
// Returns its exit code, or -1 if it did not exit normally.
inline int signal_when(pid_t pid, int signal, std::chrono::seconds timeout, const std::function<bool()>& ready) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline && !ready())
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, signal);
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

}  // namespace swarmtune::test
