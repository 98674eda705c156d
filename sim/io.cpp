#include "sim/io.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

namespace swarmtune::sim {

namespace {

// "a directory", "a character device" ...: what a non-regular file is, for messages.
std::string kind_of(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  // rename() would replace a device node or FIFO with a regular file (as root, /dev/null).
  struct stat existing {};
  if (::stat(path.c_str(), &existing) == 0 && !S_ISREG(existing.st_mode))
    throw std::runtime_error("cannot write " + path + ": it is " + kind_of(existing.st_mode) +
                             ", not a regular file; outputs are regular files");
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, data, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write " + path + ": " + reason);
    }
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + reason);
  }
  remove_stale_temporaries(path);
}

bool process_gone(long pid) { return pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH; }

int remove_stale_temporaries(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const std::string prefix = target.filename().string() + ".tmp.";
  std::error_code ec;
  int removed = 0;
  for (fs::directory_iterator it(target.has_parent_path() ? target.parent_path() : fs::path("."), ec), end;
       !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!name.starts_with(prefix) || name.size() == prefix.size() || name.size() > prefix.size() + 9) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(digits);
    if (!process_gone(pid)) continue;  // a live writer may still be writing its temporary
    if (fs::remove(it->path(), ec)) ++removed;
  }
  return removed;
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
  const auto fail = [&](const std::string& why) {
    throw std::runtime_error("cannot read file '" + path + "': " + why);
  };
  // O_NONBLOCK: opening a FIFO with no writer returns at once instead of waiting for one; the
  // type check below then refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) fail(std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    fail(reason);
  }
  if (!S_ISREG(info.st_mode)) {
    ::close(fd);
    fail("it is " + kind_of(info.st_mode) + (S_ISDIR(info.st_mode) ? "" : ", not a regular file"));
  }
  const auto too_big = [&] {
    ::close(fd);
    fail(fmt::format("it holds more than {} bytes, the most this reader takes", max_bytes));
  };
  if (static_cast<unsigned long long>(info.st_size) > max_bytes) too_big();
  std::string out(static_cast<std::size_t>(info.st_size), '\0');
  std::size_t got = 0;
  char extra = 0;
  while (true) {  // to the end, which may come before or after st_size if the file changes
    char* into = got < out.size() ? out.data() + got : &extra;
    const std::size_t room = got < out.size() ? out.size() - got : 1;
    const ssize_t n = ::read(fd, into, room);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      ::close(fd);
      fail(reason);
    }
    if (n == 0) break;
    if (got >= out.size()) {  // grew while read: take what comes, up to the cap
      if (out.size() >= max_bytes) too_big();
      out.push_back(extra);
    }
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  out.resize(got);
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);  // one row at a time; names are short
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string nearest(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    if (c == word) continue;
    // A word that begins a longer name ("--theta" of "--theta-rate") is as near as a typo.
    const std::size_t d =
        word.size() >= 3 && c.size() > word.size() && c.compare(0, word.size(), word) == 0 ? 1 : edit_distance(word, c);
    if (d < best_distance) best_distance = d, best = c;
  }
  return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string near = nearest(word, candidates);
  return near.empty() ? std::string() : fmt::format(" (did you mean '{}'?)", near);
}

void refuse_inside_live_run(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  if (path.empty()) return;
  std::error_code ec;
  const fs::path whole = fs::absolute(fs::path(path), ec).lexically_normal();
  if (ec) return;  // no current directory: nothing above it can be told
  for (fs::path up = whole.parent_path(); !up.empty(); up = up.parent_path()) {
    const fs::path lock = up / "lock";
    struct stat info {};
    if (::stat(lock.c_str(), &info) == 0 && S_ISREG(info.st_mode)) {
      const int fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC);
      if (fd >= 0) {
        const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
        ::close(fd);  // releases the probe's shared lock, if it took one
        if (held)
          throw std::invalid_argument(fmt::format(
              "{} {}: it is inside {}, the folder of a swarmtune run that is still going ({} is locked); writing "
              "there would damage that run: choose a path outside it",
              flag, path, up.string(), lock.string()));
      }
    }
    if (up == up.parent_path()) break;
  }
}

void require_output_file(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  if (path.empty()) return;
  refuse_inside_live_run(path, flag);
  const auto refuse = [&](const std::string& why) {
    throw std::invalid_argument(fmt::format("{} {}: {}", flag, path, why));
  };
  if (path.back() == '/') refuse("names a directory; it must name a file");
  struct stat info {};
  if (::stat(path.c_str(), &info) == 0) {
    if (!S_ISREG(info.st_mode))
      refuse("it is " + kind_of(info.st_mode) + "; it must name a regular file (or a new one)");
    return;
  }
  // Missing: the nearest existing folder above it must be a folder (write_file_atomic creates the rest).
  for (fs::path up = fs::path(path).parent_path(); !up.empty(); up = up.parent_path()) {
    if (::stat(up.c_str(), &info) == 0) {
      if (!S_ISDIR(info.st_mode)) refuse(fmt::format("{} is {}, not a directory", up.string(), kind_of(info.st_mode)));
      return;
    }
    if (up == up.parent_path()) break;
  }
}

void require_writable_dir(const std::string& dir, const std::string& flag) {
  refuse_inside_live_run(dir, flag);
  struct stat info {};
  if (::stat(dir.c_str(), &info) == 0 && !S_ISDIR(info.st_mode))
    throw std::invalid_argument(
        fmt::format("{} {}: it is {}; it must name a directory", flag, dir, kind_of(info.st_mode)));
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(flag + " " + dir + ": cannot create the directory: " + ec.message());
  const std::string probe = (std::filesystem::path(dir) / (".write-probe." + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(flag + " " + dir + ": cannot write there: " + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

FileLock::FileLock(const std::string& path, const std::string& holder, Release release) {
  for (int attempt = 0;; ++attempt) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error("cannot open the lock file " + path + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      ::close(fd_);
      if (error == EWOULDBLOCK) throw std::runtime_error(holder + " (" + path + " is locked)");
      throw std::runtime_error("cannot lock " + path + ": " + std::strerror(error));
    }
    if (release == Release::keep_file) return;
    // A holder that removes its file may have unlinked it between our open and our flock: then
    // what we hold is no longer `path`, and whoever opens `path` next would hold it too.
    struct stat held {
    }, named{};
    if (::fstat(fd_, &held) == 0 && ::stat(path.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
        held.st_ino == named.st_ino) {
      remove_ = path;
      return;
    }
    ::close(fd_);
    if (attempt == 100) throw std::runtime_error("cannot lock " + path + ": it keeps being replaced");
  }
}

FileLock::~FileLock() {
  if (!remove_.empty()) ::unlink(remove_.c_str());  // while still held: see the constructor
  ::close(fd_);
}

std::vector<std::string_view> csv_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  for (std::size_t comma; (comma = line.find(',', start)) != std::string_view::npos; start = comma + 1)
    fields.push_back(line.substr(start, comma - start));
  fields.push_back(line.substr(start));
  return fields;
}

std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto byte = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (byte < 0x20 || byte == 0x7f) {
      out += fmt::format("\\u{:04x}", byte);
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string one_line(std::string_view text) {
  std::string out(text);
  for (char& ch : out)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return out;
}

std::string gzip(std::string_view data) {
  if (data.size() > std::numeric_limits<uInt>::max()) throw std::runtime_error("gzip: input over 4 GiB");
  z_stream z{};
  // 15 window bits + 16: a gzip wrapper (header with mtime 0, CRC-32 and length trailer).
  if (deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw std::runtime_error("gzip: zlib could not start deflate");
  std::string out(deflateBound(&z, static_cast<uLong>(data.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&z, Z_FINISH);
  const std::size_t written = out.size() - z.avail_out;
  deflateEnd(&z);
  if (status != Z_STREAM_END) throw std::runtime_error("gzip: deflate did not finish");
  out.resize(written);
  return out;
}

std::string gunzip(std::string_view data, const std::string& path, std::size_t max_bytes) {
  const auto fail = [&](const std::string& why) { throw std::runtime_error(fmt::format("{}: {}", path, why)); };
  if (data.size() < 2 || static_cast<unsigned char>(data[0]) != 0x1f || static_cast<unsigned char>(data[1]) != 0x8b)
    fail("not a gzip file (it does not start with the gzip magic bytes 1f 8b)");
  if (data.size() > std::numeric_limits<uInt>::max()) fail("over 4 GiB, more than this reader takes");
  z_stream z{};
  if (inflateInit2(&z, 15 + 16) != Z_OK) fail("zlib could not start inflate");
  std::string out;
  char chunk[1 << 16];
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  int status = Z_OK;
  while (true) {
    z.next_out = reinterpret_cast<Bytef*>(chunk);
    z.avail_out = sizeof chunk;
    status = inflate(&z, Z_NO_FLUSH);
    const std::size_t got = sizeof chunk - z.avail_out;
    if (status != Z_OK && status != Z_STREAM_END && !(status == Z_BUF_ERROR && got > 0)) break;
    if (out.size() + got > max_bytes) {
      inflateEnd(&z);
      fail(fmt::format("inflates to more than {} bytes, the most this file can hold here", max_bytes));
    }
    out.append(chunk, got);
    if (status == Z_STREAM_END) {
      if (z.avail_in == 0) break;  // the last member
      if (inflateReset(&z) != Z_OK) break;
    } else if (z.avail_in == 0 && got == 0) {
      status = Z_BUF_ERROR;
      break;
    }
  }
  inflateEnd(&z);
  if (status == Z_STREAM_END) return out;
  if (status == Z_DATA_ERROR)
    fail(fmt::format("damaged gzip data ({})", z.msg ? z.msg : "bad deflate stream or checksum"));
  fail("cut short: the gzip data ends inside a member (a write that was interrupted)");
  return out;
}

}  // namespace swarmtune::sim
