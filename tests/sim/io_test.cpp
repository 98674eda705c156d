// sim/io.h's gzip pair: what evaluations.jsonl.gz of a long GA run is written and read with.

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
  for (int i = 0; i < n; ++i) out += "{\"generation\":" + std::to_string(i / 64) + ",\"index\":" + std::to_string(i) + "}\n";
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
  const std::string zeros(10 << 20, '0');   // 10 MiB that deflate to about 10 KiB
  const std::string bomb = gzip(zeros);
  EXPECT_LT(bomb.size(), std::size_t{64} << 10);
  EXPECT_THAT(message_of([&] { gunzip(bomb, "runs/bomb.gz", 1 << 20); }),
              AllOf(HasSubstr("runs/bomb.gz"), HasSubstr("more than 1048576 bytes")));
  EXPECT_EQ(gunzip(bomb, "runs/bomb.gz", zeros.size()).size(), zeros.size());
}

}  // namespace
}  // namespace swarmtune::sim
