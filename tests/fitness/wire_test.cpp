// The MPI backend's messages (fitness/wire.h): what is encoded decodes to the same values, bit
// for bit, and a truncated or corrupt message is an error naming what is wrong, never a read past
// the end or a huge allocation.

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "fitness/wire.h"

namespace swarmtune::fitness::wire {
namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no exception)";
}

Results some_results() {
  Results r;
  r.batch = 7;
  r.first = 40;
  JobResult a;
  a.record.chosen = 1;
  a.record.start = 0.1 + 0.2;  // not a short decimal
  a.record.duration = 3599.0;
  a.record.run_duration = 3600.0;
  a.record.target = true;
  a.record.final_counts = {1.0, 8.0, 1.0};
  a.record.episodes = 3;
  JobResult b;
  b.record.run_duration = 60.0;
  b.record.start = std::numeric_limits<double>::denorm_min();
  b.error = "variant tight trial 0 (seed 0x1): could not place";
  b.value = -0.1;  // a program's fitness (not a short decimal: every bit must come back)
  r.jobs = {a, b};
  return r;
}

bool same_bits(double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; }

TEST(Wire, ResultsComeBackBitForBit) {
  const Results r = some_results();
  const Results back = decode_results(encode(r));
  EXPECT_EQ(back.batch, 7u);
  EXPECT_EQ(back.first, 40u);
  ASSERT_EQ(back.jobs.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const TrialRecord &x = r.jobs[k].record, &y = back.jobs[k].record;
    EXPECT_EQ(x.chosen, y.chosen);
    EXPECT_TRUE(same_bits(x.start, y.start));
    EXPECT_TRUE(same_bits(x.duration, y.duration));
    EXPECT_TRUE(same_bits(x.run_duration, y.run_duration));
    EXPECT_EQ(x.target, y.target);
    EXPECT_EQ(x.final_counts, y.final_counts);
    EXPECT_EQ(x.episodes, y.episodes);
    EXPECT_EQ(r.jobs[k].error, back.jobs[k].error);
    EXPECT_TRUE(same_bits(r.jobs[k].value, back.jobs[k].value));
  }
}

TEST(Wire, ContextBatchWorkAndTextComeBack) {
  const Context c = decode_context(encode(Context{"ssa", "name = \"p\"\n", 3}));
  EXPECT_EQ(c.engine, "ssa");
  EXPECT_EQ(c.protocol_toml, "name = \"p\"\n");
  EXPECT_EQ(c.threads, 3);
  const Batch b = decode_batch(encode(Batch{2, 11, 5, 4, {{0.3, 1e-300}, {1.0, 600.0}}}));
  EXPECT_EQ(b.id, 2u);
  EXPECT_EQ(b.seed, 11u);
  EXPECT_EQ(b.round, 5u);
  EXPECT_EQ(b.purpose, 4u);
  ASSERT_EQ(b.candidates.size(), 2u);
  EXPECT_TRUE(same_bits(b.candidates[0].rho, 1e-300));
  EXPECT_EQ(b.candidates[1].theta, 1.0);
  const Work w = decode_work(encode(Work{2, 64, 32}));
  EXPECT_EQ(w.first, 64u);
  EXPECT_EQ(w.count, 32u);
  EXPECT_EQ(decode_text(encode_text("rank 2: bad")), "rank 2: bad");
}

TEST(Wire, AnNDimensionalCandidatesSettingsComeBack) {
  Candidate c{0.5, 1e4, {{"mean_run_duration", 0.1 + 0.2}, {"decision_period", 20.0}}};
  const Batch b = decode_batch(encode(Batch{1, 2, 3, 4, {c, {1.0, 600.0}}}));
  ASSERT_EQ(b.candidates.size(), 2u);
  ASSERT_EQ(b.candidates[0].extra.size(), 2u);
  EXPECT_EQ(b.candidates[0].extra[0].key, "mean_run_duration");
  EXPECT_TRUE(same_bits(b.candidates[0].extra[0].value, 0.1 + 0.2));
  EXPECT_EQ(b.candidates[0].extra[1].key, "decision_period");
  EXPECT_TRUE(b.candidates[1].extra.empty());
  // A settings count larger than the bytes left is refused before it allocates.
  Bytes bytes = encode(Batch{1, 2, 3, 4, {{0.5, 1e4}}});
  const std::uint64_t huge = 1ULL << 59;
  std::memcpy(bytes.data() + bytes.size() - 8, &huge, 8);
  EXPECT_NE(message_of([&] { decode_batch(bytes); }).find("a length of 576460752303423488"), std::string::npos);
}

TEST(Wire, TruncatedMessagesAreErrorsNamingTheMessage) {
  Bytes bytes = encode(some_results());
  bytes.resize(bytes.size() - 3);
  EXPECT_NE(message_of([&] { decode_results(bytes); }).find("MPI message (results) is malformed"), std::string::npos);
  const Bytes work = encode(Work{1, 2, 3});
  EXPECT_NE(message_of([&] { decode_work(std::span(work).first(work.size() - 1)); }).find("(work)"), std::string::npos);
  Bytes longer = work;
  longer.push_back(std::byte{0});
  EXPECT_NE(message_of([&] { decode_work(longer); }).find("1 bytes left over"), std::string::npos);
}

TEST(Wire, AHugeLengthIsRejectedBeforeAnyAllocation) {
  Bytes bytes = encode(Batch{1, 1, 1, 1, {}});
  // The candidate count is the last 8 bytes: claim 2^60 candidates in a 40-byte message.
  const std::uint64_t huge = 1ULL << 60;
  std::memcpy(bytes.data() + bytes.size() - 8, &huge, 8);
  EXPECT_NE(message_of([&] { decode_batch(bytes); }).find("a length of 1152921504606846976"), std::string::npos);
}

}  // namespace
}  // namespace swarmtune::fitness::wire
