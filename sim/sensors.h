#pragma once
// The e-puck's sensors: eight IR proximity sensors with a sampled distance → reading response,
// and a ground sensor that says which resource lies under a point ahead of the centre.

#include <array>
#include <span>
#include <vector>

#include "sim/rng.h"
#include "sim/scenario.h"

namespace swarmtune::sim {

inline constexpr int kProximitySensors = 8;
// Bearings in degrees, counter-clockwise from the front (docs/simulator.md).
inline constexpr std::array<double, kProximitySensors> kSensorBearingDeg = {17, 50, 90, 150, 210, 270, 310, 343};

// The sampled response resampled onto a uniform 0.5 mm grid at start-up, so a reading in the
// step loop is one multiply and one linear interpolation.
class IrResponse {
 public:
  explicit IrResponse(const SensorParams& params);
  // Noise-free reading for an obstacle surface at `distance` m from the sensor along its axis.
  double operator()(double distance) const {
    if (distance >= range_) return 0.0;
    const double u = (distance < 0.0 ? 0.0 : distance) * inv_step_;
    const auto i = static_cast<std::size_t>(u);
    const double f = u - static_cast<double>(i);
    return table_[i] + f * (table_[i + 1] - table_[i]);
  }
  double range() const { return range_; }  // m, reading is 0 from here on

 private:
  std::vector<double> table_;
  double inv_step_ = 0.0;
  double range_ = 0.0;
};

// Linear interpolation in the sampled table itself (the reference the resampled one follows).
double interpolate_response(const SensorParams& params, double distance);

// Angular factor of one sensor for an obstacle whose centre is seen at angle α off its axis:
// (cos α − cos a)/(1 − cos a) inside the cone of half-angle a, 0 outside — 1 on the axis,
// falling smoothly to 0 at the cone's edge, and computed without inverse trigonometry.
inline double aperture_factor(double cos_alpha, double cos_aperture) {
  return cos_alpha <= cos_aperture ? 0.0 : (cos_alpha - cos_aperture) / (1.0 - cos_aperture);
}

// The eight readings of a robot at (x, y) with heading (c, s), from discs of radius
// `body_radius` centred at (ox[k], oy[k]) and the arena wall. Readings from robots and from the
// wall are returned apart, so a caller can tell what triggered avoidance. Noise: each non-zero
// reading is multiplied by (1 + σ·N(0,1)), floored at 0; a zero reading draws nothing.
struct ProximityReadings {
  std::array<double, kProximitySensors> robots{};
  std::array<double, kProximitySensors> wall{};
  double total(int k) const { return robots[static_cast<std::size_t>(k)] + wall[static_cast<std::size_t>(k)]; }
};

// Standard normal deviates from a 4096-entry inverse-CDF table with linear interpolation: one
// raw draw per deviate, no logarithm, and bounded: the table's extreme entries are
// Φ⁻¹(0.5/4096) ≈ ∓3.668, so |z| ≤ kNoiseBound always, which lets the controller skip sensing
// exactly when no obstacle could reach the threshold even with the largest noise.
inline constexpr double kNoiseBound = 3.67;
double bounded_normal(Rng& rng);

struct SensorGeometry {
  std::array<double, kProximitySensors> cb{}, sb{};  // cos, sin of each bearing
  double body_radius = 0.035;
  double arena_radius = 1.0;
  double cos_aperture = 0.5;
  double noise = 0.0;
  // A centre closer to the arena's middle than this (squared) cannot see the wall on any
  // sensor: every axis reaches the wall beyond the IR range (1 nm margin for rounding).
  double wall_clear2 = 0.0;
  explicit SensorGeometry(const Scenario& scenario);
};

// `sensors` lists which of the eight to compute (the others are left untouched).
void read_proximity(const SensorGeometry& geometry, const IrResponse& response, double x, double y, double c, double s,
                    const double* ox, const double* oy, int count, Rng* noise_rng, ProximityReadings& out,
                    std::span<const int> sensors);
void read_proximity(const SensorGeometry& geometry, const IrResponse& response, double x, double y, double c, double s,
                    const double* ox, const double* oy, int count, Rng* noise_rng, ProximityReadings& out);

// Largest obstacle distance (m from the sensor) at which a reading can still exceed the
// threshold, noise included; beyond it sensing cannot trigger avoidance.
double trigger_distance(const SensorParams& params);

}  // namespace swarmtune::sim
