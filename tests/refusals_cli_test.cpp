// Refused input, end to end (results/RELIABILITY.md) (SWARMTUNE_BINARY): seeds are unsigned 64-bit integers or refused; SIGTERM
// exits 143; the linear ρ encoding prints a true log10 ρ; a damaged landscape (junk, off-grid or
// duplicated rows, a broken meta) is refused naming the file; two landscapes never share a file;
// a huge grid is refused up front; refine --from a bad file is one line naming it; refine and
// compare refuse an unwritable --out before optimising.

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <regex>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/cli.h"

namespace {

namespace fs = std::filesystem;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::signal_when;
using swarmtune::test::slurp;
using swarmtune::test::spawn;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

class RefusalsCli : public swarmtune::test::TempDirTest {
 protected:
  RefusalsCli() : TempDirTest("swarmtune_refusals_") {}
  void SetUp() override {
    if (!swarmtune::test::have_binary()) GTEST_SKIP() << "swarmtune not built";
    TempDirTest::SetUp();
  }
  std::string path(const std::string& name) const { return "'" + (dir_ / name).string() + "'"; }
};

TEST_F(RefusalsCli, SeedThatIsNotAnUnsigned64BitIntegerIsRefused) {
  for (const char* seed : {"-1", "18446744073709551616", "1e23", "-18446744073709551615", "0x10", "12abc"}) {
    const Result r = run(std::string("evaluate --engine model --trials 1 --theta 1 --rho 600 --seed ") + seed);
    EXPECT_NE(r.status, 0) << seed;
    EXPECT_THAT(r.output, HasSubstr("is not a whole number in [0, 18446744073709551615]")) << seed;
  }
  const Result top = run("evaluate --engine model --trials 1 --theta 1 --rho 600 --json --seed 18446744073709551615");
  EXPECT_EQ(top.status, 0) << top.output;
}

TEST_F(RefusalsCli, SigtermCheckpointsAndExits143) {
  const fs::path out = dir_ / "run";
  const std::string log = (dir_ / "run.log").string();
  const pid_t pid = spawn({"evolve", "--engine", "model", "--population", "4", "--trials", "1", "--held-out-trials",
                           "1", "--threads", "1", "--generations", "100000000", "--out", out.string()},
                          log);
  ASSERT_GE(pid, 0);
  // Signal once a generation is on disk (the handler is installed by then).
  EXPECT_EQ(signal_when(pid, SIGTERM, std::chrono::seconds(60),
                        [&] { return slurp(out / "generations.csv").find("\n0,") != std::string::npos; }),
            143)
      << slurp(log);
  EXPECT_THAT(slurp(log), HasSubstr(" generations are checkpointed in "));
}

TEST_F(RefusalsCli, LinearRhoEncodingPrintsTheLog10OfRho) {
  const Result r =
      run("evolve --engine model --population 4 --generations 2 --trials 1 --held-out-trials 1 "
          "--threads 1 --rho-encoding linear --out " +
          path("linear"));
  ASSERT_EQ(r.status, 0) << r.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex(R"(rho = ([0-9.e+-]+) \(log10 rho = ([0-9.e+-]+)\))")))
      << r.output;
  EXPECT_NEAR(std::stod(m[2].str()), std::log10(std::stod(m[1].str())), 2e-3) << r.output;
}

const std::string kLandscape = "landscape --engine model --trials 1 --threads 1 --theta 0:1:2 --log-rho 0:9:2 --out ";

class LandscapeFile : public RefusalsCli {
 protected:
  void SetUp() override {
    RefusalsCli::SetUp();
    if (IsSkipped()) return;
    const Result r = run(kLandscape + path("l.csv"));
    ASSERT_EQ(r.status, 0) << r.output;
    csv_ = slurp(dir_ / "l.csv");
  }
  // The landscape with its last row replaced by `row`, resumed.
  Result resumed_with_last_row(const std::string& row) {
    const std::size_t last = csv_.rfind('\n', csv_.size() - 2);
    std::ofstream(dir_ / "l.csv", std::ios::trunc) << csv_.substr(0, last + 1) << row << "\n";
    return run(kLandscape + path("l.csv"));
  }
  std::string csv_;
};

TEST_F(LandscapeFile, JunkRowIsRefusedNamingTheFileAndLine) {
  const Result r = resumed_with_last_row("0,0,NOTANUMBER,zzz");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, AllOf(HasSubstr("l.csv: line 5"), HasSubstr("the file is damaged")));
}

TEST_F(LandscapeFile, OffGridRowIsRefused) {
  std::string row = csv_.substr(csv_.rfind('\n', csv_.size() - 2) + 1);
  row.pop_back();
  const Result r = resumed_with_last_row("7" + row.substr(1));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("i = 7: must be a whole number in [0, 1]"));
}

// Numbers in the right form but impossible for the column (a damaged digit) are refused too:
// a resume would carry them on. The model engine's protocol here runs T = 3600 s.
TEST_F(LandscapeFile, ARowWhoseNumbersCannotBeWhatItsColumnHoldsIsRefused) {
  std::vector<std::string> header, row;
  std::stringstream h(csv_.substr(0, csv_.find('\n')));
  for (std::string f; std::getline(h, f, ',');) header.push_back(f);
  const std::string last = csv_.substr(csv_.rfind('\n', csv_.size() - 2) + 1);
  std::stringstream l(last.substr(0, last.size() - 1));
  for (std::string f; std::getline(l, f, ',');) row.push_back(f);
  const auto with = [&](const std::string& column, const std::string& value) {
    std::vector<std::string> changed = row;
    const auto at = std::find(header.begin(), header.end(), column);
    EXPECT_NE(at, header.end()) << column;
    changed[static_cast<std::size_t>(at - header.begin())] = value;
    std::string out;
    for (const std::string& f : changed) out += (out.empty() ? "" : ",") + f;
    return resumed_with_last_row(out);
  };
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"d", "3600.5"}, {"s", "-1"}, {"fitness", "1.5"}, {"ci_high", "nan"}, {"valid", "2"}, {"simulations", "0.5"}};
  for (const auto& [column, value] : bad) {
    const Result r = with(column, value);
    EXPECT_EQ(r.status, 2) << column;
    EXPECT_THAT(r.output, AllOf(HasSubstr("l.csv: line 5"), HasSubstr(column + " = " + value + ": must be")))
        << r.output;
  }
  // The row as written reads back.
  EXPECT_EQ(resumed_with_last_row(last.substr(0, last.size() - 1)).status, 0);
}

// Killed after the meta's write and before the rows' (the order the command writes them): the
// resume evaluates the lost points again and counts them once, from the rows it keeps.
TEST_F(LandscapeFile, AResumeAfterAKillBetweenMetaAndRowsCountsEverySimulationOnce) {
  const auto simulations = [&] {
    const std::string meta = slurp(dir_ / "l.csv.meta.json");
    const std::size_t at = meta.find("\"simulations\": ");
    return std::stol(meta.substr(at + 15));
  };
  const long straight = simulations();
  ASSERT_GT(straight, 0);
  const std::size_t last = csv_.rfind('\n', csv_.size() - 2);
  std::ofstream(dir_ / "l.csv", std::ios::trunc) << csv_.substr(0, last + 1);  // the meta still counts it
  const Result r = run(kLandscape + path("l.csv"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "l.csv"), csv_);
  EXPECT_EQ(simulations(), straight);
}

// --log10-rho is the flag's name, as log10_rho is the column's; --log-rho, the older spelling,
// gives the same landscape.
TEST_F(LandscapeFile, Log10RhoAndTheOlderLogRhoAreOneFlag) {
  std::string flags = kLandscape;
  flags.replace(flags.find("--log-rho"), 9, "--log10-rho");
  const Result r = run(flags + path("l2.csv"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "l2.csv"), csv_);
}

TEST_F(LandscapeFile, DuplicatedRowIsRefused) {
  const std::size_t first_end = csv_.find('\n', csv_.find('\n') + 1);
  const std::string first_row = csv_.substr(csv_.find('\n') + 1, first_end - csv_.find('\n') - 1);
  const Result r = resumed_with_last_row(first_row);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("appears twice"));
}

TEST_F(LandscapeFile, DamagedMetaIsRefusedNamingIt) {
  std::ofstream(dir_ / "l.csv.meta.json", std::ios::trunc) << "[]\n";
  const Result array = run(kLandscape + path("l.csv"));
  EXPECT_EQ(array.status, 2);
  EXPECT_THAT(array.output, AllOf(HasSubstr("l.csv.meta.json is damaged"), HasSubstr("not a JSON object")));
  std::ofstream(dir_ / "l.csv.meta.json", std::ios::trunc) << "{\"format\": \"swarmtune-landscape-meta/2\"}\n";
  EXPECT_THAT(run(kLandscape + path("l.csv")).output, HasSubstr("checksum does not match"));
}

TEST_F(LandscapeFile, IntactFileResumesWithNothingToDo) {
  const Result r = run(kLandscape + path("l.csv"));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("0 of 4 points to evaluate"));
  EXPECT_EQ(slurp(dir_ / "l.csv"), csv_);
}

TEST_F(RefusalsCli, SecondLandscapeOnOneFileIsRefused) {
  const std::string lock = (dir_ / "l.csv.lock").string();
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);  // what a running landscape holds
  const Result r = run(kLandscape + path("l.csv"));
  ::close(fd);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("another swarmtune landscape is writing"));
  EXPECT_FALSE(fs::exists(dir_ / "l.csv"));
}

TEST_F(RefusalsCli, HugeGridIsRefusedUpFront) {
  const Result r = run("landscape --engine model --theta 0:1:100000 --log-rho 0:9:100000 --out " + path("g.csv"));
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, AllOf(HasSubstr("10000000000 points"), HasSubstr("at most 1000000")));
}

TEST_F(RefusalsCli, RefineFromABadFileIsOneLineNamingIt) {
  std::ofstream(dir_ / "empty.json") << "";
  std::ofstream(dir_ / "cut.json") << "{\"theta\": 0.9, \"rho\"";
  std::ofstream(dir_ / "binary.json") << std::string(
      "\x7f"
      "ELF\x02\x01\x01\0\0",
      9);
  std::ofstream(dir_ / "string.json") << "{\"theta\": \"high\", \"rho\": 600}";
  fs::create_directories(dir_ / "adir");
  for (const char* name : {"empty.json", "cut.json", "binary.json", "string.json", "adir"}) {
    const Result r = run("refine --engine model --trials 1 --algorithm LN_SBPLX --budget 10 --from " + path(name));
    EXPECT_EQ(r.status, 2) << name;
    EXPECT_THAT(r.output, AllOf(HasSubstr("--from " + (dir_ / name).string() + ":"), HasSubstr("swarmtune: error:")))
        << name;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  }
}

TEST_F(RefusalsCli, UnwritableOutIsRefusedBeforeOptimising) {
  std::ofstream(dir_ / "plain") << "a file, not a directory\n";
  const Result refine =
      run("refine --engine model --trials 1 --theta 0.9 --rho 600 --algorithm LN_SBPLX "
          "--budget 20 --out " +
          path("plain/sub"));
  EXPECT_EQ(refine.status, 2);
  EXPECT_THAT(refine.output, AllOf(HasSubstr("--out"), HasSubstr("plain/sub"), Not(HasSubstr("refine: "))));
  const Result compare =
      run("compare --engine model --trials 1 --optimisers LN_SBPLX --budget 20 --repeats 1 "
          "--out " +
          path("plain/sub"));
  EXPECT_EQ(compare.status, 2);
  EXPECT_THAT(compare.output, AllOf(HasSubstr("--out"), HasSubstr("plain/sub")));
}

}  // namespace
