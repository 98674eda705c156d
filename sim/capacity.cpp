#include "sim/capacity.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "sim/io.h"
#include "sim/rng.h"
#include "sim/world.h"

namespace swarmtune::sim {
namespace {

int robots_on(const World& world, const Swarm& swarm) {
  int on = 0;
  for (std::size_t i = 0; i < swarm.x.size(); ++i) on += resource_at(world, swarm.x[i], swarm.y[i], swarm.step) == 0;
  return on;
}

}  // namespace

Scenario lone_resource(const Scenario& scenario, double radius) {
  Scenario alone = scenario;
  Resource res;
  res.radius = radius;
  res.x = 0.0;
  res.y = 0.0;
  res.target = true;
  alone.resources = {res};
  alone.controller.theta = 0.0;  // nobody decides to leave
  try {
    validate(alone);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("radius {} m: {}", radius, e.what()));
  }
  return alone;
}

FillRun fill_run(const Scenario& alone, std::uint64_t seed) {
  Rng placement(derive_seed(seed, {stream_id(Stream::placement)}));
  Rng rng(derive_seed(seed, {stream_id(Stream::robot)}));
  const World world = make_world(alone, placement);
  Swarm swarm = make_swarm(world, placement, rng);
  const long half = world.steps / 2;
  while (swarm.step < world.steps) {
    if (swarm.step == half) {
      swarm.decisions = 0;
      swarm.sum_events = swarm.sum_density = 0.0;
    }
    step(world, swarm, rng);
  }
  return {robots_on(world, swarm), swarm.decisions, swarm.sum_events, swarm.sum_density};
}

std::vector<CapacityRow> measure_capacity(const Scenario& scenario, const CapacityOptions& options) {
  validate(scenario);
  if (options.runs < 1 || options.runs > 100000)
    throw std::invalid_argument(fmt::format("runs = {}: must be in [1, 100000]", options.runs));
  std::vector<double> radii = options.radii;
  if (radii.empty())
    for (const Resource& r : scenario.resources) radii.push_back(r.radius);
  const int target = scenario.target_index();
  const double target_radius = target >= 0 ? scenario.resources[static_cast<std::size_t>(target)].radius : 0.0;

  std::vector<CapacityRow> rows;
  for (std::size_t k = 0; k < radii.size(); ++k) {
    const Scenario alone = lone_resource(scenario, radii[k]);
    CapacityRow row;
    row.radius = radii[k];
    row.robots = scenario.robots;
    row.runs = options.runs;
    row.model_s = target_radius > 0.0 ? scenario.robots * (radii[k] / target_radius) * (radii[k] / target_radius) : 0.0;
    row.placed =
        std::min(scenario.robots, robots_that_fit(radii[k] - scenario.robot.body_radius, scenario.robot.body_radius));
    double sum = 0.0, sum2 = 0.0, kept = 0.0, events = 0.0, density = 0.0;
    long windows = 0;
    row.filled_min = scenario.robots;
    // Keys are the radius in micrometres, not its position in the list, so adding a radius
    // leaves the others' runs unchanged.
    const auto radius_key = static_cast<std::uint64_t>(std::llround(radii[k] * 1e6));
    for (int run = 0; run < options.runs; ++run) {
      const auto run_key = static_cast<std::uint64_t>(run);
      {
        const FillRun fill = fill_run(alone, derive_seed(options.seed, {0, radius_key, run_key}));
        sum += fill.on;
        sum2 += static_cast<double>(fill.on) * fill.on;
        row.filled_min = std::min(row.filled_min, fill.on);
        row.filled_max = std::max(row.filled_max, fill.on);
        windows += fill.windows;
        events += fill.events;
        density += fill.density;
      }
      if (row.placed > 0) {
        const std::uint64_t seed = derive_seed(options.seed, {1, radius_key, run_key});
        Rng placement(derive_seed(seed, {stream_id(Stream::placement)}));
        Rng rng(derive_seed(seed, {stream_id(Stream::robot)}));
        const World world = make_world(alone, placement);
        Swarm swarm = make_swarm_on_resource(world, 0, row.placed, placement, rng);
        while (swarm.step < world.steps) step(world, swarm, rng);
        kept += robots_on(world, swarm);
      }
    }
    const double n = options.runs;
    row.filled = sum / n;
    row.filled_sd = std::sqrt(std::max(0.0, sum2 / n - row.filled * row.filled));
    row.kept = kept / n;
    if (windows > 0) {
      row.mean_events = events / static_cast<double>(windows);
      row.mean_density = density / static_cast<double>(windows);
    }
    rows.push_back(row);
  }
  return rows;
}

std::string capacity_to_csv(const std::vector<CapacityRow>& rows) {
  std::string out =
      "radius,robots,runs,filled,filled_sd,filled_min,filled_max,placed,kept,mean_events,mean_D,model_S\n";
  for (const CapacityRow& r : rows)
    out += fmt::format("{},{},{},{:.3f},{:.3f},{},{},{},{:.3f},{:.3f},{:.4f},{:.3f}\n", r.radius, r.robots, r.runs,
                       r.filled, r.filled_sd, r.filled_min, r.filled_max, r.placed, r.kept, r.mean_events,
                       r.mean_density, r.model_s);
  return out;
}

std::vector<std::pair<double, double>> parse_capacity_csv(std::string_view text, const std::string& source) {
  std::vector<std::string> lines;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string line(text.substr(pos, end - pos));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) lines.push_back(std::move(line));
    pos = end + 1;
  }
  const auto split = [](const std::string& line) {
    const std::vector<std::string_view> fields = csv_fields(line);
    return std::vector<std::string>(fields.begin(), fields.end());
  };
  if (lines.empty())
    throw std::invalid_argument(fmt::format("{}: empty; expected a table from swarmtune capacity --csv", source));
  const std::vector<std::string> header = split(lines[0]);
  const auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw std::invalid_argument(
        fmt::format("{}: line 1: no column '{}' (expected a table from swarmtune capacity --csv)", source, name));
  };
  const std::size_t rc = column("radius"), fc = column("filled");
  std::vector<std::pair<double, double>> curve;
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const std::vector<std::string> cells = split(lines[l]);
    if (cells.size() != header.size())
      throw std::invalid_argument(
          fmt::format("{}: line {}: {} fields, the header has {}", source, l + 1, cells.size(), header.size()));
    const auto number = [&](std::size_t c, const char* field) {
      std::size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(cells[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cells[c].size() || !std::isfinite(v) || v < 0.0)
        throw std::invalid_argument(
            fmt::format("{}: line {}: {} = '{}': must be a finite number >= 0", source, l + 1, field, cells[c]));
      return v;
    };
    const double r = number(rc, "radius"), f = number(fc, "filled");
    if (!(r > 0.0)) throw std::invalid_argument(fmt::format("{}: line {}: radius = {}: must be > 0", source, l + 1, r));
    curve.emplace_back(r, f);
  }
  if (curve.empty()) throw std::invalid_argument(fmt::format("{}: no rows below the header", source));
  std::sort(curve.begin(), curve.end());
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (curve[i].first == curve[i - 1].first)
      throw std::invalid_argument(fmt::format("{}: radius {} appears twice", source, curve[i].first));
  return curve;
}

double capacity_at(const std::vector<std::pair<double, double>>& curve, double radius, const std::string& source) {
  if (curve.empty() || radius < curve.front().first || radius > curve.back().first)
    throw std::invalid_argument(fmt::format(
        "{}: radius {} m is outside the measured radii [{}, {}] m; measure it with "
        "swarmtune capacity --radii",
        source, radius, curve.empty() ? 0.0 : curve.front().first, curve.empty() ? 0.0 : curve.back().first));
  for (std::size_t i = 1; i < curve.size(); ++i) {
    if (radius <= curve[i].first) {
      const double f = (radius - curve[i - 1].first) / (curve[i].first - curve[i - 1].first);
      return curve[i - 1].second + f * (curve[i].second - curve[i - 1].second);
    }
  }
  return curve.back().second;  // radius == the only measured one
}

}  // namespace swarmtune::sim
