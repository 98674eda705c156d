#include "fitness/wire.h"

#include <cstring>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>

namespace swarmtune::fitness::wire {

namespace {

// The fewest bytes one item takes on the wire: a length is accepted only if that many items
// could fit in what is left of the message, so a corrupt length never becomes a huge allocation.
// A candidate: θ, ρ and the count of its further settings; a setting: its key's length and value.
constexpr std::size_t kCandidateBytes = 8 + 8 + 8, kSettingBytes = 8 + 8 + 8, kJobBytes = 4 + 3 * 8 + 1 + 4 + 8 + 8 + 8,
                      kCountBytes = 8;

class Writer {
 public:
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::byte*>(&value);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  void text(const std::string& s) {
    put<std::uint64_t>(s.size());
    const auto* p = reinterpret_cast<const std::byte*>(s.data());
    bytes_.insert(bytes_.end(), p, p + s.size());
  }
  Bytes take() { return std::move(bytes_); }

 private:
  Bytes bytes_;
};

class Reader {
 public:
  Reader(std::span<const std::byte> bytes, const char* what) : bytes_(bytes), what_(what) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  // A length of items of at least `item_bytes` each.
  std::uint64_t count(std::size_t item_bytes) {
    const auto n = get<std::uint64_t>();
    if (n > (bytes_.size() - pos_) / item_bytes)
      fail(fmt::format("a length of {} with {} bytes left", n, bytes_.size() - pos_));
    return n;
  }
  std::string text() {
    const std::uint64_t n = count(1);
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  void end() const {
    if (pos_ != bytes_.size()) fail(fmt::format("{} bytes left over", bytes_.size() - pos_));
  }

 private:
  void need(std::uint64_t n) const {
    if (n > bytes_.size() - pos_) fail(fmt::format("{} bytes needed at byte {} of {}", n, pos_, bytes_.size()));
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(fmt::format("MPI message ({}) is malformed: {}", what_, why));
  }
  std::span<const std::byte> bytes_;
  const char* what_;
  std::size_t pos_ = 0;
};

}  // namespace

Bytes encode(const Context& c) {
  Writer w;
  w.text(c.engine);
  w.text(c.protocol_toml);
  w.put<std::int32_t>(c.threads);
  return w.take();
}

Bytes encode(const Batch& b) {
  Writer w;
  w.put(b.id);
  w.put(b.seed);
  w.put(b.round);
  w.put(b.purpose);
  w.put<std::uint64_t>(b.candidates.size());
  for (const Candidate& c : b.candidates) {
    w.put(c.theta);
    w.put(c.rho);
    w.put<std::uint64_t>(c.extra.size());  // an N-dimensional space's further settings
    for (const Setting& setting : c.extra) {
      w.text(setting.key);
      w.put(setting.value);
      w.text(setting.text);
    }
  }
  return w.take();
}

Bytes encode(const Work& k) {
  Writer w;
  w.put(k.batch);
  w.put(k.first);
  w.put(k.count);
  return w.take();
}

// Per job: the record's fields, its final counts, a program's value, the error text (usually
// empty). About 80 bytes for the paper's two-resource trials.
Bytes encode(const Results& r) {
  Writer w;
  w.put(r.batch);
  w.put(r.first);
  w.put<std::uint64_t>(r.jobs.size());
  for (const JobResult& job : r.jobs) {
    const TrialRecord& t = job.record;
    w.put<std::int32_t>(t.chosen);
    w.put(t.start);
    w.put(t.duration);
    w.put(t.run_duration);
    w.put<std::uint8_t>(t.target ? 1 : 0);
    w.put<std::int32_t>(t.episodes);
    w.put<std::uint64_t>(t.final_counts.size());
    for (double v : t.final_counts) w.put(v);
    w.put(job.value);
    w.text(job.error);
  }
  return w.take();
}

Bytes encode_text(const std::string& text) {
  Writer w;
  w.text(text);
  return w.take();
}

Context decode_context(std::span<const std::byte> bytes) {
  Reader r(bytes, "context");
  Context c;
  c.engine = r.text();
  c.protocol_toml = r.text();
  c.threads = r.get<std::int32_t>();
  r.end();
  return c;
}

Batch decode_batch(std::span<const std::byte> bytes) {
  Reader r(bytes, "batch");
  Batch b;
  b.id = r.get<std::uint64_t>();
  b.seed = r.get<std::uint64_t>();
  b.round = r.get<std::uint64_t>();
  b.purpose = r.get<std::uint64_t>();
  b.candidates.resize(r.count(kCandidateBytes));
  for (Candidate& c : b.candidates) {
    c.theta = r.get<double>();
    c.rho = r.get<double>();
    c.extra.resize(r.count(kSettingBytes));
    for (Setting& setting : c.extra) {
      setting.key = r.text();
      setting.value = r.get<double>();
      setting.text = r.text();
    }
  }
  r.end();
  return b;
}

Work decode_work(std::span<const std::byte> bytes) {
  Reader r(bytes, "work");
  Work k;
  k.batch = r.get<std::uint64_t>();
  k.first = r.get<std::uint64_t>();
  k.count = r.get<std::uint64_t>();
  r.end();
  return k;
}

Results decode_results(std::span<const std::byte> bytes) {
  Reader r(bytes, "results");
  Results out;
  out.batch = r.get<std::uint64_t>();
  out.first = r.get<std::uint64_t>();
  out.jobs.resize(r.count(kJobBytes));
  for (JobResult& job : out.jobs) {
    TrialRecord& t = job.record;
    t.chosen = r.get<std::int32_t>();
    t.start = r.get<double>();
    t.duration = r.get<double>();
    t.run_duration = r.get<double>();
    t.target = r.get<std::uint8_t>() != 0;
    t.episodes = r.get<std::int32_t>();
    t.final_counts.resize(r.count(kCountBytes));
    for (double& v : t.final_counts) v = r.get<double>();
    job.value = r.get<double>();
    job.error = r.text();
  }
  r.end();
  return out;
}

std::string decode_text(std::span<const std::byte> bytes) {
  Reader r(bytes, "message");
  std::string s = r.text();
  r.end();
  return s;
}

}  // namespace swarmtune::fitness::wire
