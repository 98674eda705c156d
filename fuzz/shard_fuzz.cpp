// Fuzzes the shard files of `experiment --shard` (paper::TrialStore::read_shard, what
// --merge-trials reads). Whatever a store accepts must be accepted again on top of itself (the
// same file given twice is no conflict), and its points are at most its non-empty lines.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

#include "experiments/paper/point_trials.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace swarmtune;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  paper::TrialStore store;
  try {
    store.read_shard(text, "fuzz");
  } catch (const std::invalid_argument&) {
    return 0;
  }
  std::size_t lines = 0;
  for (char c : text) lines += c == '\n';
  if (store.points() > lines + 1) std::abort();
  try {
    store.read_shard(text, "fuzz again");
  } catch (const std::invalid_argument&) {
    std::abort();
  }
  return 0;
}
