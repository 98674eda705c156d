#include "ga/landscape.h"

#include <charconv>
#include <climits>
#include <cstdint>
#include <cmath>
#include <stdexcept>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "sim/checksum.h"
#include "sim/io.h"

namespace swarmtune::ga {

double GridAxis::value(int k) const {
  if (points <= 1) return from;
  return from + (to - from) * static_cast<double>(k) / static_cast<double>(points - 1);
}

GridAxis parse_axis(std::string_view text, std::string_view flag) {
  const auto fail = [&](std::string_view why) {
    return std::invalid_argument(fmt::format("{} = \"{}\": {}; expected FROM:TO:POINTS, e.g. 0:1:21", flag, text, why));
  };
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t colon = text.find(':', start);
    parts.emplace_back(text.substr(start, colon == std::string_view::npos ? colon : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  if (parts.size() != 3) throw fail("not three fields");
  GridAxis axis;
  try {
    std::size_t used = 0;
    axis.from = std::stod(parts[0], &used);
    if (used != parts[0].size()) throw fail("FROM is not a number");
    axis.to = std::stod(parts[1], &used);
    if (used != parts[1].size()) throw fail("TO is not a number");
    axis.points = std::stoi(parts[2], &used);
    if (used != parts[2].size()) throw fail("POINTS is not an integer");
  } catch (const std::invalid_argument&) {
    throw fail("not numbers");
  } catch (const std::out_of_range&) {
    throw fail("out of range");
  }
  if (!std::isfinite(axis.from) || !std::isfinite(axis.to)) throw fail("FROM and TO must be finite");
  if (axis.points < 1 || axis.points > 100000) throw fail("POINTS must be in [1, 100000]");
  if (axis.to < axis.from) throw fail("TO must be >= FROM");
  return axis;
}

std::string landscape_header(const fitness::Protocol& protocol, const std::vector<std::string>& extra) {
  std::string header = "i,j,theta,log10_rho,rho";
  for (const std::string& name : extra) header += "," + name;
  header += ",fitness,ci_low,ci_high,n,s,d,c,valid,simulations";
  for (const fitness::Variant& v : protocol.variants) header += ",fitness_" + v.name;
  return header + "\n";
}

std::string landscape_row(int i, int j, double log10_rho, const fitness::Evaluation& e) {
  const fitness::FitnessSummary& f = e.overall;
  std::string extra;
  for (const fitness::Setting& setting : e.candidate.extra) extra += fmt::format(",{}", setting.value);
  std::string row =
      fmt::format("{},{},{},{},{}{},{},{},{},{},{},{},{},{},{}", i, j, e.candidate.theta, log10_rho, e.candidate.rho,
                  extra, f.fitness, f.ci_low, f.ci_high, f.n, f.s, f.d, f.c, e.valid ? 1 : 0, e.simulations);
  for (const fitness::FitnessSummary& v : e.per_variant) row += fmt::format(",{}", v.fitness);
  return row + "\n";
}

namespace {

bool is_number(std::string_view field) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), v);
  return !field.empty() && ec == std::errc{} && ptr == field.data() + field.size();
}

template <class T>
bool parse_whole(std::string_view field, T& out) {
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), out);
  return !field.empty() && ec == std::errc{} && ptr == field.data() + field.size();
}

// What the fitness columns can hold (landscape_row writes them): a number that is none of these
// is a damaged digit, which a resume would otherwise carry on.
template <class Bad>
void check_row_contents(const std::vector<std::string_view>& names, const std::vector<std::string_view>& fields,
                        double duration, const Bad& bad) {
  const auto value = [&](std::size_t k) {
    double v = 0.0;
    std::from_chars(fields[k].data(), fields[k].data() + fields[k].size(), v);
    return v;
  };
  int valid = 1;
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == "valid") {
      const double v = value(k);
      if (v != 0.0 && v != 1.0) throw bad(fmt::format("valid = {}: must be 0 or 1", fields[k]));
      valid = static_cast<int>(v);
    }
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string_view name = names[k];
    const double v = value(k);
    if (name == "fitness" || name == "ci_low" || name == "ci_high" || name == "n" || name == "c" ||
        name.starts_with("fitness_")) {
      if (std::isnan(v) ? valid == 1 : !(v >= 0.0 && v <= 1.0))
        throw bad(fmt::format("{} = {}: must be in [0, 1]{}", name, fields[k], valid ? "" : " or nan"));
    } else if (name == "s" || name == "d") {
      if (std::isnan(v) ? valid == 1 : !(v >= 0.0 && v <= duration))
        throw bad(fmt::format("{} = {}: must be a time in [0, {}] s (the protocol's run)", name, fields[k], duration));
    } else if (name == "simulations") {
      if (!(v >= 0.0 && v == std::floor(v) && v < 9e15))
        throw bad(fmt::format("simulations = {}: must be a whole number >= 0", fields[k]));
    }
  }
}

}  // namespace

LandscapeFile parse_landscape(std::string_view text, const std::string& path, const std::string& header,
                              const GridAxis& theta, const GridAxis& log_rho, const LandscapeColumns& columns) {
  if (!text.starts_with(header))
    throw std::runtime_error(
        fmt::format("{}: its header is not this protocol's landscape header ({}); use another --out or "
                    "delete it",
                    path, header.substr(0, header.size() - 1)));
  const std::vector<std::string_view> names = sim::csv_fields(std::string_view(header).substr(0, header.size() - 1));
  LandscapeFile out;
  std::size_t pos = header.size();
  int line_number = 1;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // torn last line: recomputed
    ++line_number;
    const std::string_view line(text.data() + pos, end - pos);
    const auto bad = [&](std::string_view what) {
      const std::string shown(line.substr(0, 120));
      return std::runtime_error(fmt::format("{}: line {} (\"{}\"): {}; the file is damaged: fix or delete it", path,
                                            line_number, shown, what));
    };
    const std::vector<std::string_view> fields = sim::csv_fields(line);
    if (fields.size() != names.size())
      throw bad(fmt::format("{} fields, the header has {}", fields.size(), names.size()));
    int i = -1, j = -1;
    if (!parse_whole(fields[0], i) || i < 0 || i >= theta.points)
      throw bad(fmt::format("i = {}: must be a whole number in [0, {}]", fields[0], theta.points - 1));
    if (!parse_whole(fields[1], j) || j < 0 || j >= log_rho.points)
      throw bad(fmt::format("j = {}: must be a whole number in [0, {}]", fields[1], log_rho.points - 1));
    // The axes' columns hold the grid's values there; every other field is a number.
    const double want_x = columns.x_value ? columns.x_value(theta.value(i)) : theta.value(i);
    const double want_y = columns.y_value ? columns.y_value(log_rho.value(j)) : log_rho.value(j);
    double th = 0.0, lr = 0.0;
    if (!parse_whole(fields[columns.x], th) || th != want_x)
      throw bad(fmt::format("{} = {}: must be the grid's {} at i = {} ({})", names[columns.x], fields[columns.x],
                            names[columns.x], i, want_x));
    if (!parse_whole(fields[columns.y], lr) || lr != want_y)
      throw bad(fmt::format("{} = {}: must be the grid's {} at j = {} ({})", names[columns.y], fields[columns.y],
                            names[columns.y] == "log10_rho" ? "log10 rho" : names[columns.y], j, want_y));
    for (std::size_t k = 2; k < fields.size(); ++k)
      if (k != columns.x && k != columns.y && !is_number(fields[k]))
        throw bad(fmt::format("{} = {}: must be a number", names[k], fields[k]));
    check_row_contents(names, fields, columns.duration, bad);
    for (std::size_t k = 0; k < names.size(); ++k)
      if (names[k] == "simulations") {
        long n = 0;
        std::from_chars(fields[k].data(), fields[k].data() + fields[k].size(), n);
        out.simulations += n;
      }
    if (!out.done.emplace(i, j).second) throw bad(fmt::format("(i, j) = ({}, {}) appears twice", i, j));
    out.rows.append(line).append("\n");
    pos = end + 1;
  }
  return out;
}

namespace {
constexpr const char* kMetaFormat = "swarmtune-landscape-meta/2";
}  // namespace

std::string landscape_meta_text(nlohmann::json state) {
  state.erase("checksum");
  state["format"] = kMetaFormat;
  state["checksum"] = sim::checksum(state.dump(2));
  return state.dump(2) + "\n";
}

bool same_landscape(const nlohmann::json& a, const nlohmann::json& b) {
  const auto canonical = [](nlohmann::json id) {
    for (const char* key : {"theta", "log_rho"}) {
      if (!id.contains(key) || !id[key].is_string()) continue;
      try {
        const GridAxis axis = parse_axis(id[key].get<std::string>(), key);
        id[key] = fmt::format("{}:{}:{}", axis.from, axis.to, axis.points);
      } catch (const std::invalid_argument&) {
        // not a grid: compared as written
      }
    }
    return id;
  };
  return canonical(a) == canonical(b);
}

LandscapeMeta parse_landscape_meta(std::string_view text, const std::string& path) {
  const auto damaged = [&path](const std::string& why) {
    return std::runtime_error(
        fmt::format("{} is damaged: {}; delete the landscape (and this file) to start again", path, why));
  };
  using nlohmann::json;
  json stored;
  try {
    stored = json::parse(text);
  } catch (const json::exception& e) {
    throw damaged(fmt::format("not JSON ({})", e.what()));
  }
  if (!stored.is_object()) throw damaged("not a JSON object");
  if (stored.contains("format") || stored.contains("checksum")) {
    if (stored.value("format", json()) != kMetaFormat)
      throw damaged(fmt::format("format = {}: must be \"{}\"", stored.value("format", json()).dump(), kMetaFormat));
    json body = stored;
    body.erase("checksum");
    body.erase("format");
    if (stored.value("checksum", json()) != json::parse(landscape_meta_text(body)).value("checksum", json()))
      throw damaged("checksum does not match its content (the file was cut or edited)");
  }
  LandscapeMeta meta;
  const json wall = stored.value("wall_s", json(0.0));
  if (!wall.is_number() || !std::isfinite(wall.get<double>()) || wall.get<double>() < 0.0)
    throw damaged(fmt::format("wall_s = {}: must be a finite number >= 0", wall.dump()));
  const json sims = stored.value("simulations", json(0));
  if (!sims.is_number_unsigned() || sims.get<std::uint64_t>() > static_cast<std::uint64_t>(LONG_MAX))
    throw damaged(fmt::format("simulations = {}: must be a whole number >= 0", sims.dump()));
  meta.wall_s = wall.get<double>();
  meta.simulations = sims.get<long>();
  meta.identity = stored;
  for (const char* key : {"wall_s", "simulations", "format", "checksum"}) meta.identity.erase(key);
  return meta;
}

LandscapeFile read_landscape(const std::string& path, const std::string& header, const GridAxis& theta,
                             const GridAxis& log_rho, const LandscapeColumns& columns) {
  return parse_landscape(sim::read_file(path), path, header, theta, log_rho, columns);
}

}  // namespace swarmtune::ga
