#include "ga/landscape.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "sim/io.h"

namespace swarmtune::ga {

double GridAxis::value(int k) const {
  if (points <= 1) return from;
  return from + (to - from) * static_cast<double>(k) / static_cast<double>(points - 1);
}

GridAxis parse_axis(std::string_view text, std::string_view flag) {
  const auto fail = [&](std::string_view why) {
    return std::invalid_argument(
        fmt::format("{} = \"{}\": {}; expected FROM:TO:POINTS, e.g. 0:1:21", flag, text, why));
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

std::string landscape_header(const fitness::Protocol& protocol) {
  std::string header = "i,j,theta,log10_rho,rho,fitness,ci_low,ci_high,n,s,d,c,valid,simulations";
  for (const fitness::Variant& v : protocol.variants) header += ",fitness_" + v.name;
  return header + "\n";
}

std::string landscape_row(int i, int j, double log10_rho, const fitness::Evaluation& e) {
  const fitness::FitnessSummary& f = e.overall;
  std::string row = fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}", i, j,
                                e.candidate.theta, log10_rho, e.candidate.rho, f.fitness,
                                f.ci_low, f.ci_high, f.n, f.s, f.d, f.c, e.valid ? 1 : 0,
                                e.simulations);
  for (const fitness::FitnessSummary& v : e.per_variant) row += fmt::format(",{}", v.fitness);
  return row + "\n";
}

LandscapeFile read_landscape(const std::string& path, const std::string& header) {
  const std::string text = sim::read_file(path);
  if (!text.starts_with(header))
    throw std::runtime_error(fmt::format(
        "{}: its header is not this protocol's landscape header ({}); use another --out or "
        "delete it", path, header.substr(0, header.size() - 1)));
  LandscapeFile out;
  std::size_t pos = header.size();
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;   // torn last line: recomputed
    const std::string_view line(text.data() + pos, end - pos);
    int i = 0, j = 0;
    const std::size_t comma = line.find(',');
    const std::size_t comma2 = line.find(',', comma + 1);
    const auto a = std::from_chars(line.data(), line.data() + comma, i);
    const auto b = std::from_chars(line.data() + comma + 1, line.data() + comma2, j);
    if (comma == std::string_view::npos || comma2 == std::string_view::npos ||
        a.ec != std::errc{} || b.ec != std::errc{})
      throw std::runtime_error(fmt::format("{}: cannot read row \"{}\"", path, line));
    out.done.emplace(i, j);
    out.rows.append(line).append("\n");
    pos = end + 1;
  }
  return out;
}

}  // namespace swarmtune::ga
