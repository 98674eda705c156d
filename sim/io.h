#pragma once
// Small file helpers shared by every layer.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace swarmtune::sim {

// The most any reader takes by default: the largest data file a run writes (a landscape of a
// million points, the evaluations of a long GA run) is well under it.
inline constexpr std::size_t kMaxReadBytes = std::size_t{1} << 30;  // 1 GiB
// The most a settings file (scenario, protocol, run file, best.json, capacity table) may hold.
inline constexpr std::size_t kMaxSettingsBytes = std::size_t{64} << 20;  // 64 MiB

// Writes `content` to `path` atomically: a temporary file beside it, flushed, then renamed over
// the target, so a reader sees the old file or the new one, never a half-written one. A target
// that exists and is not a regular file (a device such as /dev/null, a FIFO, a directory) is
// refused, never replaced.
void write_file_atomic(const std::string& path, const std::string& content);
// Removes the temporaries `path`.tmp.PID that writers killed before their rename left beside
// `path` (write_file_atomic calls it after each write): only those whose process PID is gone.
// Returns how many it removed.
int remove_stale_temporaries(const std::string& path);
// Whether process `pid` is gone: kill(pid, 0) fails with ESRCH. A live process, or one we may not
// signal, is not: what it left (a temporary, a folder) may still be in use. For files named by the
// pid that made them.
bool process_gone(long pid);
// Whole file; throws std::runtime_error naming the path if it cannot be read, is not a regular
// file (a directory, a device such as /dev/zero, a FIFO: refused at once, never waited on) or
// holds more than `max_bytes`.
std::string read_file(const std::string& path, std::size_t max_bytes = kMaxReadBytes);
// For an output flag that names a file: throws std::invalid_argument naming `flag` and `path`
// when the path exists and is not a regular file, ends in '/', or lies under something that is
// not a directory, so a command refuses it before any work. An empty path is no output: fine.
void require_output_file(const std::string& path, const std::string& flag);
// Throws std::invalid_argument naming `flag`, `path` and the folder when `path` lies inside a run
// folder a running swarmtune holds: a folder above it (its parent and up) with a `lock` file that
// another process has locked (FileLock). A write there would corrupt that run (an evolve's
// evaluations.jsonl, say). require_output_file and require_writable_dir ask it; a folder's own
// lock is the command's to take (FileLock), not checked here. The probe holds the lock shared for
// an instant, never waiting.
void refuse_inside_live_run(const std::string& path, const std::string& flag);
// Creates `dir` if needed (refusing a path that exists and is not a directory) and proves a file can be written in it (a probe file, removed), so a
// command can refuse an unwritable --out before hours of work; throws std::runtime_error naming
// `flag`, the directory and the reason.
void require_writable_dir(const std::string& dir, const std::string& flag);
// `text` with every line break replaced by a space: parser messages (toml++'s span lines) become
// the one line the CLI prints per error.
std::string one_line(std::string_view text);
// Levenshtein distance between two names.
std::size_t edit_distance(std::string_view a, std::string_view b);
// The candidate nearest `word` when it is near enough to be a typo (at most 2 edits, or a third of
// the word's length for a long word; a word that begins a longer name counts as one edit); "" if
// none is.
std::string nearest(std::string_view word, const std::vector<std::string>& candidates);
// For a refusal of an unknown name: " (did you mean 'NAME'?)" with nearest(word, candidates), or
// "" when none is near.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);
// `text` as a TOML basic string: in double quotes, with quotes, backslashes and control characters
// escaped (\uXXXX), so that any text reads back as itself.
std::string toml_string(std::string_view text);
// The comma-separated fields of one line of the CSV files swarmtune writes and reads (no quoting:
// none of them quotes), an empty last field kept ("a,b," has three). Views into `line`.
std::vector<std::string_view> csv_fields(std::string_view line);
// A number read from TOML, with -0 read as 0. The writers print a double the shortest way that
// reads back ({}), and that prints -0.0 as "-0", which TOML reads as the integer 0; reading -0 as
// 0 makes every written file read back as itself (no setting means anything else by -0).
inline double toml_number(double v) { return v == 0.0 ? 0.0 : v; }

// `data` as one gzip member (zlib's deflate, level 6, no file name, mtime 0: the same input gives
// the same bytes).
std::string gzip(std::string_view data);
// The concatenated contents of every gzip member in `data` (what `zcat` prints). Throws
// std::runtime_error naming `path` if `data` is not gzip, is damaged or cut short, or would
// inflate to more than `max_bytes` (checked as it inflates, so a hostile file allocates at most
// that much).
std::string gunzip(std::string_view data, const std::string& path, std::size_t max_bytes);

// An exclusive advisory lock (flock) on `path`, created if missing, held for the object's
// lifetime; the kernel drops it when the process dies, kill -9 included. Throws
// std::runtime_error naming the path and the reason, `holder` saying who holds it when taken
// ("another swarmtune landscape is writing out.csv").
//
// With `remove`, the lock file is deleted when the lock is released (for a lock beside a user's
// own output file, which should not leave litter): it is unlinked while still held, and a taker
// checks that the file it locked is still the one at `path` (else it retries on the new one), so
// two processes never both hold it.
class FileLock {
 public:
  enum class Release { keep_file, remove_file };
  FileLock(const std::string& path, const std::string& holder, Release release = Release::keep_file);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
  std::string remove_;  // the path to unlink on release; "" to keep it
};

}  // namespace swarmtune::sim
