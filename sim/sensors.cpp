#include "sim/sensors.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace swarmtune::sim {

double interpolate_response(const SensorParams& p, double distance) {
  const auto& d = p.ir_distance;
  const auto& r = p.ir_reading;
  if (distance <= d.front()) return r.front();
  if (distance >= d.back()) return r.back();
  const auto hi = static_cast<std::size_t>(std::upper_bound(d.begin(), d.end(), distance) - d.begin());
  const std::size_t lo = hi - 1;
  const double f = (distance - d[lo]) / (d[hi] - d[lo]);
  return r[lo] + f * (r[hi] - r[lo]);
}

IrResponse::IrResponse(const SensorParams& params) {
  constexpr double step = 0.0005;  // m; the e-puck tables are sampled at ≥ 5 mm
  range_ = params.ir_distance.back();
  const auto n = static_cast<std::size_t>(std::ceil(range_ / step)) + 2;
  table_.resize(n);
  for (std::size_t i = 0; i < n; ++i) table_[i] = interpolate_response(params, static_cast<double>(i) * step);
  inv_step_ = 1.0 / step;
  // Beyond the last sample the response is its last value; a reading that is not 0 there
  // would never fade, so `range_` is where the table reaches its last sample.
}

SensorGeometry::SensorGeometry(const Scenario& scenario)
    : body_radius(scenario.robot.body_radius),
      arena_radius(scenario.arena_radius),
      cos_aperture(std::cos(scenario.sensors.ir_aperture_deg * std::numbers::pi / 180.0)),
      noise(scenario.sensors.ir_noise) {
  // From a sensor at p, |p| ≤ |centre| + r, the wall is at least R − |p| away along any axis.
  const double clear = scenario.arena_radius - scenario.robot.body_radius - scenario.sensors.ir_distance.back() - 1e-9;
  wall_clear2 = clear > 0.0 ? clear * clear : 0.0;
  for (std::size_t k = 0; k < kProximitySensors; ++k) {
    const double b = kSensorBearingDeg[k] * std::numbers::pi / 180.0;
    cb[k] = std::cos(b);
    sb[k] = std::sin(b);
  }
}

namespace {

struct NormalTable {
  static constexpr int kSize = 4096;
  std::array<double, kSize + 1> z{};
  NormalTable() {
    // z[i] = Φ⁻¹((i + 0.5) / kSize) by bisection on erfc; z[kSize] repeats the last entry so
    // interpolation never reads past the end.
    for (int i = 0; i < kSize; ++i) {
      const double p = (i + 0.5) / kSize;
      double lo = -10.0, hi = 10.0;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (0.5 * std::erfc(-mid / std::numbers::sqrt2) < p) lo = mid;
        else hi = mid;
      }
      z[static_cast<std::size_t>(i)] = 0.5 * (lo + hi);
    }
    z[kSize] = z[kSize - 1];
  }
};

const NormalTable& normal_table() {
  static const NormalTable table;  // immutable after its thread-safe first use
  return table;
}

}  // namespace

double bounded_normal(Rng& rng) {
  const NormalTable& t = normal_table();
  const std::uint64_t bits = rng.next();
  const auto i = static_cast<std::size_t>(bits >> 52);                                  // 12 bits: the cell
  const double f = static_cast<double>((bits >> 11) & ((1ULL << 41) - 1)) * 0x1.0p-41;  // within it
  return t.z[i] + f * (t.z[i + 1] - t.z[i]);
}

double trigger_distance(const SensorParams& p) {
  const double gain = 1.0 + kNoiseBound * p.ir_noise;
  double d = 0.0;
  for (double probe = 0.0; probe <= p.ir_distance.back(); probe += 0.0001)
    if (interpolate_response(p, probe) * gain > p.ir_threshold) d = probe;
  return d + 0.0001;
}

void read_proximity(const SensorGeometry& g, const IrResponse& response, double x, double y, double c, double s,
                    const double* ox, const double* oy, int count, Rng* noise_rng, ProximityReadings& out) {
  static constexpr std::array<int, kProximitySensors> all = {0, 1, 2, 3, 4, 5, 6, 7};
  read_proximity(g, response, x, y, c, s, ox, oy, count, noise_rng, out, all);
}

void read_proximity(const SensorGeometry& g, const IrResponse& response, double x, double y, double c, double s,
                    const double* ox, const double* oy, int count, Rng* noise_rng, ProximityReadings& out,
                    std::span<const int> sensors) {
  const double r = g.body_radius;
  const double reach = response.range();
  const bool wall_in_range = x * x + y * y >= g.wall_clear2;
  for (int sensor : sensors) {
    const auto k = static_cast<std::size_t>(sensor);
    // Sensor axis in the world frame, and the sensor's position on the body edge.
    const double ux = c * g.cb[k] - s * g.sb[k];
    const double uy = s * g.cb[k] + c * g.sb[k];
    const double px = x + r * ux;
    const double py = y + r * uy;

    double from_robots = 0.0;
    for (int j = 0; j < count; ++j) {
      const double wx = ox[j] - px;
      const double wy = oy[j] - py;
      const double dist2 = wx * wx + wy * wy;
      const double far = reach + r;
      if (dist2 >= far * far) continue;
      const double dist = std::sqrt(dist2);
      const double along = wx * ux + wy * uy;        // = dist · cos α
      if (along <= dist * g.cos_aperture) continue;  // outside the cone
      from_robots += response(dist - r) * aperture_factor(along / dist, g.cos_aperture);
    }

    // The wall along the axis: |p + t·u| = R, the positive root (p is inside the arena).
    double from_wall = 0.0;
    if (wall_in_range) {
      const double pu = px * ux + py * uy;
      const double pp = px * px + py * py;
      const double disc = pu * pu - (pp - g.arena_radius * g.arena_radius);
      const double t = -pu + std::sqrt(std::max(0.0, disc));
      if (t < reach) from_wall = response(t);
    }

    if (noise_rng && g.noise > 0.0) {
      if (from_robots > 0.0) from_robots = std::max(0.0, from_robots * (1.0 + g.noise * bounded_normal(*noise_rng)));
      if (from_wall > 0.0) from_wall = std::max(0.0, from_wall * (1.0 + g.noise * bounded_normal(*noise_rng)));
    }
    out.robots[k] = from_robots;
    out.wall[k] = from_wall;
  }
}

}  // namespace swarmtune::sim
