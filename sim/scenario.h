#pragma once
// A scenario: everything fixed about one simulated experiment. Plain value structs with the
// defaults of docs/simulator.md; validate() checks them once at the edge, the core trusts them.
// Each member is declared once more, as a setting (key, unit, bounds, doc) in sim/settings.cpp,
// which drives the reader, the writer, the per-setting checks and the searchable keys.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace swarmtune::sim {

struct Resource {
  double radius = 0.25;        // m
  std::optional<double> x, y;  // m, arena frame; both absent = seeded random placement
  bool target = false;
  double appears_at = 0.0;  // s; Figure 5 adds the target at 300 s
};

struct RobotParams {               // the e-puck
  double body_radius = 0.035;      // m
  double wheel_base = 0.053;       // m, distance between the wheels
  double max_wheel_speed = 0.129;  // m/s
  double cruise_speed = 0.1;       // m/s, forward and on-the-spot wheel speed
};

struct SensorParams {
  // Sampled IR proximity response: distance from the sensor (on the body edge) to the obstacle's
  // surface, metres → raw reading, linearly interpolated; zero beyond the last distance.
  // Source: the e-puck model of the Enki simulator (enki-community/enki, EPuck.cpp and
  // IRSensor.cpp: reading = m(c − x0²)/((x − x0)² + c − x0²), x in cm, m = 3731, x0 = 0.3 cm,
  // c = 0.7 cm², saturating at m below x0), sampled here at the points below. The paper bounds
  // the range: the sensors "detect obstacles such as arena borders or other robots in a range of
  // 10 cm or less", so the response is cut to 0 just past 10 cm (README: the simulator's choices).
  std::vector<double> ir_distance = {0.0,  0.005, 0.01, 0.015, 0.02, 0.025, 0.03,  0.04,
                                     0.05, 0.06,  0.07, 0.08,  0.09, 0.1,   0.1005};
  std::vector<double> ir_reading = {3731, 3501, 2069, 1110, 650, 418, 288, 159, 100, 69, 50, 38, 30, 24, 0};
  double ir_noise = 0.1;          // relative Gaussian noise (σ as a fraction of the reading)
  double ir_aperture_deg = 60.0;  // half-angle of a sensor's cone, degrees
  // Reading that triggers avoidance: the reading of an obstacle 10 cm away on the sensor's axis,
  // so that a robot reacts to what it can detect ("in a range of 10 cm or less", the paper).
  double ir_threshold = 24.0;
  double ground_offset = 0.03;  // m ahead of the centre: the ground sensor
};

enum class DensityMode { events_max, fixed_reference };
// What Q = θ / (1 + ρD²) is: the probability that one decision leaves (the present reading), or
// a rate per second, so that a decision every T s leaves with probability 1 − exp(−T·Q) (the
// paper's equation 1 is a rate per second; its Methods derive "the probability per-unit-time").
enum class LeaveUnit { per_decision, per_second };

struct ControllerParams {
  double theta = 1.0;  // Q = θ / (1 + ρ D²), per decision (leave_unit)
  double rho = 600.0;
  LeaveUnit leave_unit = LeaveUnit::per_decision;
  double decision_period = 30.0;   // s, also the collision-count window
  double mean_run_duration = 5.0;  // s, random walk straight runs (exponential)
  double avoid_duration = 1.0;     // s, one obstacle-avoidance manoeuvre
  double back_timeout = 5.0;       // s, BackToResource gives up after this
  // D = min(1, events / c_ref). The paper: "If the resource is crowded, D ≈ 1", so the default
  // reference is the crowded target: 22.4 events per 30 s window is the mean that `swarmtune
  // calibrate` measures with the group of 10 on the 0.25 m target (tests/sim check it still
  // does). events_max (events / e_max, e_max = window / manoeuvre) is the other convention; a ρ
  // in one converts to the other by the factor (e_max / c_ref)².
  DensityMode density = DensityMode::fixed_reference;
  double c_ref = 22.4;  // events per window giving D = 1 in fixed_reference mode
  // What counts as a collision for D, apart from what triggers avoidance (docs/simulator.md).
  // count_range = 0: a collision is the start of an avoidance manoeuvre that another robot
  // triggered (the present reading). count_range > 0 (m, at most the IR range): a collision is
  // another robot coming within count_range of the body's surface, anywhere around it, counted
  // once per approach: again only after it has been out of that range.
  double count_range = 0.0;
  bool count_walls = false;  // the arena wall counts as a collision too
  // The avoidance turn's angle, uniform in [min, max] degrees, away from the obstacle.
  double avoid_angle_min_deg = 90.0;
  double avoid_angle_max_deg = 180.0;
};

enum class Placement { outside_resources, anywhere };

struct Scenario {
  std::string name = "scenario";
  int robots = 10;
  double arena_radius = 1.0;    // m
  double duration = 3600.0;     // s
  double control_step = 0.1;    // s, 10 Hz control and integration
  double sample_period = 1.0;   // s, occupancy trace
  double placement_gap = 0.07;  // m, least free gap between randomly placed resources
  Placement initial_placement = Placement::outside_resources;
  std::vector<Resource> resources;
  RobotParams robot;
  SensorParams sensors;
  ControllerParams controller;

  int target_index() const {  // -1 if none is flagged
    for (std::size_t i = 0; i < resources.size(); ++i)
      if (resources[i].target) return static_cast<int>(i);
    return -1;
  }
};

// Throws std::invalid_argument naming the field, the value and what is allowed.
void validate(const Scenario& scenario);

// How many robots of `body_radius` can be placed at random in a disc whose centres may reach
// `reach` metres from its middle (the bound validate() applies to the arena).
int robots_that_fit(double reach, double body_radius);

// TOML in, validated Scenario out. `source` names the file in error messages.
Scenario parse_scenario(std::string_view toml_text, const std::string& source);
Scenario load_scenario(const std::string& path);
// The resolved scenario with every default written out, as TOML.
std::string scenario_to_toml(const Scenario& scenario);

// The scalar keys a parameter space may search (ga/space.h), each a number of the scenario:
// theta, rho, decision_period, mean_run_duration, avoid_duration, back_timeout, c_ref (the
// [controller] table), ir_threshold, ir_noise, ir_aperture_deg (the [sensors] table),
// cruise_speed (the [robot] table), then the readings count_range, avoid_angle_min_deg,
// avoid_angle_max_deg and the two switches leave_per_second (0: Q per decision, 1: per second)
// and count_walls (0 or 1) of the [controller] table. In this order.
const std::vector<std::string_view>& setting_keys();
bool is_setting_key(std::string_view key);
// Whether a setting is a switch (leave_per_second, count_walls): 0 or 1, an integer in a space.
bool is_switch_key(std::string_view key);
// Whether a setting is a time the scenario counts in whole control steps (decision_period,
// avoid_duration, back_timeout): validate() refuses any other value of it.
bool is_step_time_key(std::string_view key);
// Sets one of setting_keys() to `value` (no check: validate() the scenario after every change);
// throws std::invalid_argument for an unknown key, and for a switch given anything but 0 or 1.
void apply_setting(Scenario& scenario, std::string_view key, double value);
// The scenario's value of a setting key (the default a parameter keeps when not searched).
double setting_value(const Scenario& scenario, std::string_view key);

// Figure 4A: target 0.25 m + large 0.45 m, 10 robots, 1 m arena, 3600 s, θ = 1, ρ = 600.
Scenario figure4a_scenario();

}  // namespace swarmtune::sim
