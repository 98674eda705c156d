#pragma once
// A tuner that runs as a child process and asks us for evaluations (irace in R, Optuna in
// Python): the plumbing both families share. The child gets a script in a temporary folder, our
// answers on its stdin (one end of a socket pair, so that our writes never raise SIGPIPE if it
// dies) and a pipe to us on its fd 3 for its requests; its own stdout and stderr go to a log in
// the folder, whose tail is the error message when it fails. Every message names `label`
// ("irace", "optuna").

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace swarmtune::ga::driver {

// A temporary folder (swarmtune-LABEL-PID-XXXXXX), removed with everything in it when this goes;
// making one first removes every swarmtune-LABEL-PID-* whose process is gone (a run ended by
// SIGTERM or kill -9 unwinds nothing).
class TempDir {
 public:
  explicit TempDir(std::string_view label);
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  Fd(Fd&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { reset(); }
  int get() const { return fd_; }
  void reset();

 private:
  int fd_;
};

// The child: killed and reaped if still running when this goes (an error on our side).
class Child {
 public:
  explicit Child(pid_t pid) : pid_(pid) {}
  Child(Child&& other) noexcept : pid_(other.pid_) { other.pid_ = -1; }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child();
  int wait();  // the raw waitpid status

 private:
  pid_t pid_;
};

// Lines from a file descriptor; false at end of file.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}
  bool next(std::string& line);

 private:
  int fd_;
  std::string buffer_;
};

// A started child: `to_child` is its stdin, `from_child` its fd 3.
struct Spawned {
  Child child;
  Fd to_child, from_child;
  std::string command;  // argv joined by spaces, for messages
};
// Starts argv[0] (looked up on PATH) with `argv`, stdout and stderr into `log`; throws naming
// `label`, the command and `install` (what to install) if it cannot start.
Spawned spawn(std::string_view label, const std::vector<std::string>& argv, const std::filesystem::path& log,
              std::string_view install);

void send_all(std::string_view label, int fd, std::string_view text);  // throws naming label
std::vector<std::string_view> words(std::string_view line);            // split on spaces
// A whole number or a double, every character of `text`; else throws "LABEL: WHO sent an
// unreadable line 'LINE'".
long to_long(std::string_view text, std::string_view line, std::string_view who);
std::size_t to_size(std::string_view text, std::string_view line, std::string_view who);
double to_double(std::string_view text, std::string_view line, std::string_view who);
// The last `count` non-empty lines of a file, joined by " | " (one error line).
std::string tail(const std::filesystem::path& path, std::size_t count);
void write_text(std::string_view label, const std::filesystem::path& path, std::string_view text);
// "exited with status 3", "was killed by signal 9", from a waitpid status.
std::string how_it_ended(int status);

}  // namespace swarmtune::ga::driver
