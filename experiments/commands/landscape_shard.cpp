#include "experiments/commands/landscape_shard.h"

#include <charconv>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

#include "ga/landscape.h"
#include "sim/io.h"

namespace swarmtune::cli {

std::string Shard::text() const { return fmt::format("{}/{}", index, count); }

Shard parse_shard(std::string_view text) {
  const auto fail = [&](std::string_view why) {
    return std::invalid_argument(
        fmt::format("--shard = \"{}\": {}; expected I/N with 0 <= I < N, "
                    "e.g. 0/8",
                    text, why));
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) throw fail("no '/'");
  Shard s;
  const auto a = std::from_chars(text.data(), text.data() + slash, s.index);
  const auto b = std::from_chars(text.data() + slash + 1, text.data() + text.size(), s.count);
  if (a.ec != std::errc{} || a.ptr != text.data() + slash || b.ec != std::errc{} || b.ptr != text.data() + text.size())
    throw fail("I and N must be integers");
  if (s.count < 1 || s.count > 100000) throw fail("N must be in [1, 100000]");
  if (s.index < 0 || s.index >= s.count) throw fail("I must be in [0, N)");
  return s;
}

MergedRows merge_shards(const std::vector<std::string>& files, const nlohmann::json& identity,
                        const std::string& header, const ga::GridAxis& theta, const ga::GridAxis& log_rho) {
  MergedRows out;
  for (const std::string& file : files) {
    const std::string meta_path = file + ".meta.json";
    if (!std::filesystem::exists(meta_path))
      throw std::runtime_error(fmt::format("--merge: {} has no {}; cannot tell how it was made", file, meta_path));
    nlohmann::json stored;
    try {
      stored = nlohmann::json::parse(sim::read_file(meta_path, sim::kMaxSettingsBytes));
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(fmt::format("--merge: {}: not JSON ({})", meta_path, e.what()));
    }
    nlohmann::json stored_id = stored;
    for (const char* key : {"wall_s", "simulations", "shard", "format", "checksum"}) stored_id.erase(key);
    if (!ga::same_landscape(stored_id, identity))
      throw std::runtime_error(
          fmt::format("--merge: {} was made with another protocol, seed, engine or grid than this command's "
                      "({}); give the flags its shards were run with",
                      file, meta_path));
    out.wall_s += stored.value("wall_s", 0.0);
    out.simulations += stored.value("simulations", 0L);
    const ga::LandscapeFile shard = ga::read_landscape(file, header, theta, log_rho);
    std::size_t pos = 0;
    while (pos < shard.rows.size()) {
      const std::size_t end = shard.rows.find('\n', pos);
      const std::string line = shard.rows.substr(pos, end + 1 - pos);
      pos = end + 1;
      int i = 0, j = 0;
      const std::size_t comma = line.find(',');
      std::from_chars(line.data(), line.data() + comma, i);
      std::from_chars(line.data() + comma + 1, line.data() + line.size(), j);
      const auto [at, added] = out.rows.emplace(std::pair{i, j}, line);
      if (!added && at->second != line)
        throw std::runtime_error(
            fmt::format("--merge: point (i = {}, j = {}) differs between {} and an "
                        "earlier file",
                        i, j, file));
    }
  }
  return out;
}

}  // namespace swarmtune::cli
