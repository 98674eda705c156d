#pragma once
// A checksum for the files a run resumes from (checkpoint.json, a landscape's meta and rows):
// 64-bit FNV-1a, written as "fnv1a64:" and 16 hex digits. It catches a truncated, torn or
// hand-edited file, not a deliberate forgery; that is all a resume needs.

#include <cstdint>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace swarmtune::sim {

inline constexpr std::uint64_t fnv1a64_offset = 0xcbf29ce484222325ULL;

// The hash of `bytes`; from `h`, the hash of a file grown by appends carried on over the new
// bytes (fnv1a64(a + b) == fnv1a64(b, fnv1a64(a))), without reading the file again.
constexpr std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = fnv1a64_offset) {
  for (const char ch : bytes) {
    h ^= static_cast<unsigned char>(ch);
    h *= 0x100000001b3ULL;
  }
  return h;
}

inline std::string checksum(std::string_view bytes) { return fmt::format("fnv1a64:{:016x}", fnv1a64(bytes)); }

}  // namespace swarmtune::sim
