#pragma once
// Small file helpers shared by every layer.

#include <string>

namespace swarmtune::sim {

// Writes `content` to `path` atomically: a temporary file beside it, flushed, then renamed over
// the target, so a reader sees the old file or the new one, never a half-written one.
void write_file_atomic(const std::string& path, const std::string& content);
// Whole file; throws std::runtime_error naming the path if it cannot be read.
std::string read_file(const std::string& path);

}  // namespace swarmtune::sim
