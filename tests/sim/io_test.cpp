// sim/io.h's gzip pair: what evaluations.jsonl.gz of a long GA run is written and read with;
// and its readers and writers: regular files only, reads capped.

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/io.h"
#include "tests/support/messages.h"

namespace swarmtune::sim {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

constexpr auto message_of = [](auto&& f) { return test::message_of<std::runtime_error>(f); };

std::string lines(int n) {
  std::string out;
  for (int i = 0; i < n; ++i)
    out += "{\"generation\":" + std::to_string(i / 64) + ",\"index\":" + std::to_string(i) + "}\n";
  return out;
}

TEST(Gzip, RoundTripsAndIsTheSameBytesEveryTime) {
  const std::string text = lines(5000);
  const std::string packed = gzip(text);
  EXPECT_EQ(packed, gzip(text));              // no time stamp in the header
  EXPECT_LT(packed.size(), text.size() / 4);  // JSON lines compress well
  EXPECT_EQ(gunzip(packed, "x.gz", text.size()), text);
  EXPECT_EQ(gunzip(gzip(""), "x.gz", 0), "");
}

TEST(Gzip, ConcatenatedMembersInflateToTheConcatenation) {
  const std::string a = lines(100), b = lines(7);
  EXPECT_EQ(gunzip(gzip(a) + gzip(b), "x.gz", a.size() + b.size()), a + b);
}

TEST(Gzip, EveryBadInputNamesTheFileAndSaysWhat) {
  const std::string text = lines(3000);
  const std::string packed = gzip(text);
  EXPECT_THAT(message_of([&] { gunzip("plain text", "runs/a.gz", 1 << 20); }),
              AllOf(HasSubstr("runs/a.gz"), HasSubstr("not a gzip file")));
  EXPECT_THAT(message_of([&] { gunzip(packed.substr(0, packed.size() / 2), "runs/a.gz", 1 << 20); }),
              AllOf(HasSubstr("runs/a.gz"), HasSubstr("cut short")));
  std::string damaged = packed;
  for (std::size_t i = 20; i < 40; ++i) damaged[i] = static_cast<char>(damaged[i] ^ 0x33);
  EXPECT_THAT(message_of([&] { gunzip(damaged, "runs/a.gz", 1 << 20); }),
              AllOf(HasSubstr("runs/a.gz"), HasSubstr("damaged")));
  // A trailer whose CRC does not match the data.
  std::string bad_crc = packed;
  bad_crc[bad_crc.size() - 6] = static_cast<char>(bad_crc[bad_crc.size() - 6] ^ 1);
  EXPECT_THAT(message_of([&] { gunzip(bad_crc, "runs/a.gz", 1 << 20); }), HasSubstr("damaged"));
  // Trailing bytes that are not another member.
  EXPECT_THAT(message_of([&] { gunzip(packed + "junk", "runs/a.gz", 1 << 20); }), HasSubstr("damaged"));
}

TEST(Gzip, InflatingPastTheLimitIsRefusedBeforeItAllocatesMore) {
  const std::string zeros(10 << 20, '0');  // 10 MiB that deflate to about 10 KiB
  const std::string bomb = gzip(zeros);
  EXPECT_LT(bomb.size(), std::size_t{64} << 10);
  EXPECT_THAT(message_of([&] { gunzip(bomb, "runs/bomb.gz", 1 << 20); }),
              AllOf(HasSubstr("runs/bomb.gz"), HasSubstr("more than 1048576 bytes")));
  EXPECT_EQ(gunzip(bomb, "runs/bomb.gz", zeros.size()).size(), zeros.size());
}

// A fresh scratch folder per test.
std::filesystem::path scratch(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("swarmtune_io_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(ReadFile, SomethingThatIsNotARegularFileIsRefusedAtOnceNamingIt) {
  const auto dir = scratch("read");
  const std::string fifo = (dir / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  const auto started = std::chrono::steady_clock::now();
  // A FIFO with no writer would block a plain open; /dev/zero would be read forever.
  EXPECT_THAT(message_of([&] { read_file(fifo); }),
              AllOf(HasSubstr("'" + fifo + "'"), HasSubstr("a FIFO (named pipe), not a regular file")));
  EXPECT_THAT(message_of([] { read_file("/dev/zero"); }),
              AllOf(HasSubstr("'/dev/zero'"), HasSubstr("a character device, not a regular file")));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 5.0);
  EXPECT_THAT(message_of([&] { read_file(dir.string()); }), HasSubstr("it is a directory"));
  EXPECT_THAT(message_of([&] { read_file((dir / "missing").string()); }), HasSubstr("No such file"));
  std::filesystem::remove_all(dir);
}

TEST(ReadFile, AFileLargerThanTheCapIsRefusedAndOneWithinItIsReadWhole) {
  const auto dir = scratch("cap");
  const std::string path = (dir / "big.txt").string();
  std::ofstream(path) << std::string(1000, 'x');
  EXPECT_EQ(read_file(path, 1000), std::string(1000, 'x'));
  EXPECT_THAT(message_of([&] { read_file(path, 999); }),
              AllOf(HasSubstr("'" + path + "'"), HasSubstr("more than 999 bytes")));
  std::ofstream(path, std::ios::trunc) << "";
  EXPECT_EQ(read_file(path), "");
  std::filesystem::remove_all(dir);
}

TEST(WriteFileAtomic, ATargetThatIsNotARegularFileIsRefusedNotReplaced) {
  const auto dir = scratch("write");
  const std::string fifo = (dir / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  EXPECT_THAT(message_of([&] { write_file_atomic(fifo, "data"); }),
              AllOf(HasSubstr(fifo), HasSubstr("a FIFO (named pipe), not a regular file")));
  struct stat info {};
  ASSERT_EQ(::stat(fifo.c_str(), &info), 0);
  EXPECT_TRUE(S_ISFIFO(info.st_mode));
  EXPECT_THAT(message_of([&] { write_file_atomic(dir.string(), "data"); }), HasSubstr("a directory"));
  // No temporary file is left behind by a refusal.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator{}), 1);
  std::filesystem::remove_all(dir);
}

// A writer killed between writing its temporary and the rename leaves NAME.tmp.PID; the next
// write of NAME removes it once PID is gone, and leaves a live writer's and other files alone.
TEST(WriteFileAtomic, TemporariesOfWritersThatAreGoneAreRemovedByTheNextWrite) {
  const auto dir = scratch("stale");
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);  // its pid is now free
  const std::string path = (dir / "table.csv").string();
  const std::string dead = path + ".tmp." + std::to_string(child);
  const std::string live = path + ".tmp." + std::to_string(::getppid());  // our parent is alive
  std::ofstream(dead) << "half";
  std::ofstream(live) << "being written";
  std::ofstream(dir / "other.csv.tmp.1") << "another file's";
  write_file_atomic(path, "rows\n");
  EXPECT_FALSE(std::filesystem::exists(dead));
  EXPECT_TRUE(std::filesystem::exists(live));
  EXPECT_TRUE(std::filesystem::exists(dir / "other.csv.tmp.1"));
  EXPECT_EQ(read_file(path), "rows\n");
  EXPECT_EQ(remove_stale_temporaries(path), 0) << "nothing left to remove";
  std::filesystem::remove_all(dir);
}

TEST(RequireOutputFile, NamesTheFlagAndWhatThePathIs) {
  const auto dir = scratch("out");
  const std::string fifo = (dir / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::ofstream(dir / "plain") << "x";
  const auto refusal = [](const std::string& path) {
    return test::message_of([&] { require_output_file(path, "--out"); });
  };
  EXPECT_THAT(refusal(fifo), AllOf(HasSubstr("--out " + fifo + ": it is a FIFO"), HasSubstr("regular file")));
  EXPECT_THAT(refusal("/dev/null"), HasSubstr("--out /dev/null: it is a character device"));
  EXPECT_THAT(refusal(dir.string()), HasSubstr("it is a directory"));
  EXPECT_THAT(refusal((dir / "new").string() + "/"), HasSubstr("names a directory"));
  EXPECT_THAT(refusal((dir / "plain" / "t.csv").string()), HasSubstr((dir / "plain").string() + " is a regular file"));
  EXPECT_EQ(refusal((dir / "plain").string()), "");              // replaced atomically: fine
  EXPECT_EQ(refusal((dir / "a" / "b" / "t.csv").string()), "");  // folders made on writing
  EXPECT_EQ(refusal("relative.csv"), "");
  EXPECT_EQ(refusal(""), "");
  std::filesystem::remove_all(dir);
}

TEST(FileLock, ASecondTakerIsRefusedAndARemovingLockLeavesNoFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "swarmtune_io_test_lock";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "out.csv.lock").string();
  {
    const FileLock held(path, "another one is writing out.csv", FileLock::Release::remove_file);
    EXPECT_TRUE(std::filesystem::exists(path));
    try {
      FileLock second(path, "another one is writing out.csv", FileLock::Release::remove_file);
      FAIL() << "a held lock must refuse a second taker";
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("another one is writing out.csv (" + path + " is locked)"));
    }
    EXPECT_TRUE(std::filesystem::exists(path));  // the refused taker removed nothing
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  { const FileLock again(path, "x", FileLock::Release::remove_file); }  // free again once released
  { const FileLock kept(path, "x"); }
  EXPECT_TRUE(std::filesystem::exists(path));  // the default keeps its file (a run folder's lock)
  std::filesystem::remove_all(dir);
}

// A folder whose lock another process (here: another open file) holds is a live run: nothing may be
// written inside it, at any depth; once it is released, the same paths are fine.
TEST(FileLock, AnOutputInsideAFolderALiveRunHoldsIsRefusedNamingTheFolder) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "swarmtune_io_test_live";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "run" / "sub");
  const std::string inside = (dir / "run" / "evaluations.jsonl").string();
  const auto refusal = [](const std::function<void()>& write) {
    try {
      write();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  {
    const FileLock live((dir / "run" / "lock").string(), "another swarmtune evolve is running");
    EXPECT_THAT(refusal([&] { require_output_file(inside, "--out"); }),
                AllOf(HasSubstr("--out " + inside + ": it is inside " + (dir / "run").string()),
                      HasSubstr("still going"), HasSubstr("choose a path outside it")));
    EXPECT_THAT(refusal([&] { require_output_file((dir / "run" / "sub" / "x.csv").string(), "--poses"); }),
                HasSubstr("--poses"));
    EXPECT_THAT(refusal([&] { require_writable_dir((dir / "run" / "sub").string(), "--out"); }),
                HasSubstr("it is inside " + (dir / "run").string()));
    EXPECT_EQ(refusal([&] { require_output_file((dir / "beside.csv").string(), "--out"); }), "");
  }
  EXPECT_EQ(refusal([&] { require_output_file(inside, "--out"); }), "");  // a stopped run's folder: fine
  EXPECT_EQ(refusal([&] { require_writable_dir((dir / "run" / "sub").string(), "--out"); }), "");
  std::filesystem::remove_all(dir);
}

TEST(DidYouMean, NamesTheNearestCandidateOnlyWhenItIsClose) {
  EXPECT_EQ(did_you_mean("robot", {"arena_radius", "robots", "duration"}), " (did you mean 'robots'?)");
  EXPECT_EQ(did_you_mean("parameter", {"ga", "parameters"}), " (did you mean 'parameters'?)");
  EXPECT_EQ(did_you_mean("durtaion", {"duration", "decision_period"}), " (did you mean 'duration'?)");
  EXPECT_EQ(did_you_mean("colour", {"robots", "duration"}), "");  // nothing near
  EXPECT_EQ(did_you_mean("x", {}), "");
}

}  // namespace
}  // namespace swarmtune::sim
