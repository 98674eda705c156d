#include "sim/settings.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace swarmtune::sim {

constexpr Choice kPlacements[] = {{"outside_resources", ""}, {"anywhere", ""}};
constexpr Choice kDensityModes[] = {{"events_max", ""}, {"fixed_reference", ""}};
constexpr Choice kLeaveUnits[] = {{"decision", "Q per decision"}, {"second", "Q per second"}};

// The tables, in file order: the order scenario_to_toml writes and the reader reads them (the
// first bad key of a file is the one reported). The defaults are the structs' initialisers.

const SettingTable<Scenario>& scenario_settings() {
  static const SettingTable<Scenario> table = {
      "",
      "The top level of a scenario file. `readings = \"NAME\"` (sim/readings.h) is read first and "
      "applies a named set of readings, which the file's own keys override; `[[resources]]` lists the "
      "resources (below).",
      {
          {.key = "name", .text = &Scenario::name, .doc = "the scenario's label in files and progress lines"},
          {.key = "robots",
           .integer = &Scenario::robots,
           .bounds = at_least(1),
           .bound_note = "at most as many as fit the arena at random (sim::robots_that_fit)",
           .doc = "group size; 10 is the paper's group of Figure 4"},
          {.key = "arena_radius",
           .number = &Scenario::arena_radius,
           .unit = "m",
           .bounds = above(0),
           .bound_note = "≤ 1000 × robot.body_radius",
           .file_comment = "m",
           .doc = "radius of the circular arena; 1 m is Figure 4A's (the paper's Table 1 scales it with N)"},
          {.key = "duration",
           .number = &Scenario::duration,
           .unit = "s",
           .bounds = above(0),
           .step_time = true,
           .file_comment = "s",
           .doc = "length of one experiment; 3600 s is the paper's T"},
          {.key = "control_step",
           .number = &Scenario::control_step,
           .unit = "s",
           .bounds = within(1e-4, 1.0),
           .file_comment = "s",
           .doc = "one control and integration step; 0.1 s (10 Hz) is the simulator's choice (docs/simulator.md)"},
          {.key = "sample_period",
           .number = &Scenario::sample_period,
           .unit = "s",
           .bounds = above(0),
           .bound_note = "≥ control_step, ≤ duration",
           .step_time = true,
           .file_comment = "s, occupancy trace",
           .doc = "sampling period of the occupancy trace (sim/trace.h); the simulator's choice"},
          {.key = "placement_gap",
           .number = &Scenario::placement_gap,
           .unit = "m",
           .bounds = at_least(0),
           .file_comment = "m, least gap between randomly placed resources",
           .doc = "least free gap between resources placed at random; the simulator's choice"},
          {.key = "initial_placement",
           .choice = choice_of<&Scenario::initial_placement>(),
           .choices = kPlacements,
           .doc = "where the robots start: off every resource, or anywhere in the arena"},
      }};
  return table;
}

const SettingTable<Resource>& resource_settings() {
  static const SettingTable<Resource> table = {
      "resources",
      "One `[[resources]]` entry per resource (shelter), in order; at most 127, at most one target, none "
      "overlapping another or the arena's edge.",
      {
          {.key = "radius",
           .number = &Resource::radius,
           .unit = "m",
           .bounds = above(0),
           .bound_note = "< arena_radius",
           .doc = "the resource's radius; 0.25 m is the paper's target of Figure 4A"},
          {.key = "x",
           .optional_number = &Resource::x,
           .unit = "m",
           .bound_note = "x and y both or neither; the disc inside the arena",
           .doc = "centre, arena frame; absent: placed at random (seeded)"},
          {.key = "y",
           .optional_number = &Resource::y,
           .unit = "m",
           .bound_note = "x and y both or neither; the disc inside the arena",
           .doc = "centre, arena frame; absent: placed at random (seeded)"},
          {.key = "target", .boolean = &Resource::target, .doc = "the resource the fitness rewards choosing"},
          {.key = "appears_at",
           .number = &Resource::appears_at,
           .unit = "s",
           .bounds = at_least(0),
           .step_time = true,
           .doc = "when the resource appears; Figure 5 adds the target at 300 s"},
      }};
  return table;
}

const SettingTable<ControllerParams>& controller_settings() {
  static const SettingTable<ControllerParams> table = {
      "controller",
      "The controller of the paper's Materials and Methods (docs/simulator.md, \"The controller\").",
      {
          {.key = "theta",
           .number = &ControllerParams::theta,
           .bounds = within(0.0, 1.0),
           .search_rank = 1,
           .doc = "θ of Q = θ / (1 + ρD²); 1 is the paper's"},
          {.key = "rho",
           .number = &ControllerParams::rho,
           .bounds = at_least(0),
           .search_rank = 2,
           .doc = "ρ of Q = θ / (1 + ρD²); 600 is the paper's (in the fixed_reference convention here)"},
          {.key = "decision_period",
           .number = &ControllerParams::decision_period,
           .unit = "s",
           .bounds = above(0),
           .bound_note = "≥ control_step",
           .step_time = true,
           .search_rank = 3,
           .doc = "a robot on a resource decides to leave every this often, also the collision-count window; "
                  "30 s is the paper's"},
          {.key = "mean_run_duration",
           .number = &ControllerParams::mean_run_duration,
           .unit = "s",
           .bounds = above(0),
           .search_rank = 4,
           .doc = "mean of the random walk's exponential straight runs (docs/simulator.md, \"The controller\")"},
          {.key = "avoid_duration",
           .number = &ControllerParams::avoid_duration,
           .unit = "s",
           .bounds = above(0),
           .bound_note = "≤ decision_period",
           .step_time = true,
           .search_rank = 5,
           .doc = "one obstacle-avoidance manoeuvre, a turn on the spot (docs/simulator.md, \"The controller\")"},
          {.key = "back_timeout",
           .number = &ControllerParams::back_timeout,
           .unit = "s",
           .bounds = above(0),
           .step_time = true,
           .search_rank = 6,
           .doc = "BackToResource gives up after this; 5 s is the paper's (\"If 5 seconds have elapsed\")"},
          {.key = "density",
           .choice = choice_of<&ControllerParams::density>(),
           .choices = kDensityModes,
           .doc = "D = min(1, events / c_ref) (fixed_reference), or events / e_max with e_max = "
                  "decision_period / avoid_duration (events_max); docs/simulator.md, \"The density estimate D\""},
          {.key = "c_ref",
           .number = &ControllerParams::c_ref,
           .unit = "events",
           .bounds = above(0),
           .search_rank = 7,
           .doc = "events per window giving D = 1 (fixed_reference): the crowded target's mean, 22.4, that "
                  "`swarmtune calibrate` measures (the paper: \"If the resource is crowded, D ≈ 1\")"},
          {.key = "leave_unit",
           .choice = choice_of<&ControllerParams::leave_unit>(),
           .choices = kLeaveUnits,
           .search_rank = 15,
           .search_key = "leave_per_second",
           .written_if_any_differs = true,
           .doc = "Q as the probability that one decision leaves, or a rate per second (the paper's equation 1 "
                  "is a rate; its Methods decide every 30 s)"},
          {.key = "count_range",
           .number = &ControllerParams::count_range,
           .unit = "m",
           .bound_note = "in [0, the IR range: the last distance the sensors read above 0]; at most 63 robots "
                         "within it",
           .search_rank = 12,
           .written_if_any_differs = true,
           .doc = "what counts as a collision for D: 0, an avoidance another robot triggered; > 0, another robot "
                  "coming within this of the body (docs/simulator.md)"},
          {.key = "count_walls",
           .boolean = &ControllerParams::count_walls,
           .search_rank = 16,
           .written_if_any_differs = true,
           .doc = "the arena wall counts as a collision too (the paper counts \"collisions with other robots\")"},
          {.key = "avoid_angle_min_deg",
           .number = &ControllerParams::avoid_angle_min_deg,
           .unit = "°",
           .bounds = within(0.0, 180.0),
           .search_rank = 13,
           .written_if_any_differs = true,
           .doc = "least avoidance turn, away from the obstacle; not in the paper (docs/simulator.md)"},
          {.key = "avoid_angle_max_deg",
           .number = &ControllerParams::avoid_angle_max_deg,
           .unit = "°",
           .bounds = within(0.0, 180.0),
           .bound_note = "≥ avoid_angle_min_deg",
           .search_rank = 14,
           .written_if_any_differs = true,
           .doc = "largest avoidance turn (uniform between the two); not in the paper (docs/simulator.md)"},
      }};
  return table;
}

const SettingTable<RobotParams>& robot_settings() {
  static const SettingTable<RobotParams> table = {
      "robot",
      "The e-puck's geometry and speeds (docs/simulator.md, \"Bodies and motion\").",
      {
          {.key = "body_radius",
           .number = &RobotParams::body_radius,
           .unit = "m",
           .bounds = above(0),
           .bound_note = "< arena_radius",
           .doc = "the e-puck's body, 0.035 m (its published geometry)"},
          {.key = "wheel_base",
           .number = &RobotParams::wheel_base,
           .unit = "m",
           .bounds = above(0),
           .bound_note = "≤ 2 × body_radius",
           .doc = "distance between the wheels, 0.053 m (the e-puck's published geometry)"},
          {.key = "max_wheel_speed",
           .number = &RobotParams::max_wheel_speed,
           .unit = "m/s",
           .bounds = above(0),
           .doc = "the e-puck's top wheel speed, 0.129 m/s (its published data)"},
          {.key = "cruise_speed",
           .number = &RobotParams::cruise_speed,
           .unit = "m/s",
           .bounds = above(0),
           .bound_note = "≤ max_wheel_speed, ≤ body_radius / control_step",
           .search_rank = 11,
           .doc = "forward and on-the-spot wheel speed, below the e-puck's top speed (docs/simulator.md, \"Bodies and "
                  "motion\")"},
      }};
  return table;
}

const SettingTable<SensorParams>& sensor_settings() {
  static const SettingTable<SensorParams> table = {
      "sensors",
      "The e-puck's infra-red proximity sensors and its ground sensor (docs/simulator.md, \"Sensing\").",
      {
          {.key = "ir_distance",
           .numbers = &SensorParams::ir_distance,
           .unit = "m",
           .bound_note = "at least 2, from 0 strictly increasing, ≤ 1000 × robot.body_radius",
           .doc = "distances of the sampled IR response, sensor to obstacle surface (Enki's e-puck model, cut "
                  "to 0 past the paper's 10 cm)"},
          {.key = "ir_reading",
           .numbers = &SensorParams::ir_reading,
           .bound_note = "one per distance, ≥ 0, never rising, the last 0",
           .doc = "the raw reading at each distance, interpolated linearly (Enki's e-puck model: "
                  "enki-community/enki, EPuck.cpp, IRSensor.cpp)"},
          {.key = "ir_noise",
           .number = &SensorParams::ir_noise,
           .bounds = at_least(0),
           .search_rank = 9,
           .doc = "relative Gaussian noise, σ as a fraction of the reading; 10 %, the simulator's choice"},
          {.key = "ir_aperture_deg",
           .number = &SensorParams::ir_aperture_deg,
           .unit = "°",
           .bounds = within(1.0, 90.0),
           .search_rank = 10,
           .doc = "half-angle of a sensor's cone; 60°, the simulator's choice"},
          {.key = "ir_threshold",
           .number = &SensorParams::ir_threshold,
           .bounds = above(0),
           .search_rank = 8,
           .doc = "reading that triggers avoidance; 24 is an obstacle 10 cm away on the axis (the paper: \"in "
                  "a range of 10 cm or less\")"},
          {.key = "ground_offset",
           .number = &SensorParams::ground_offset,
           .unit = "m",
           .bound_note = "in [0, robot.body_radius]",
           .doc = "the ground sensor, this far ahead of the centre; 0.03 m, the simulator's choice"},
      }};
  return table;
}

// ---- the reference tables ----

namespace {

std::string quoted_choices(std::span<const Choice> choices) {
  std::string out;
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) out += i + 1 == choices.size() ? " or " : ", ";
    out += fmt::format("`\"{}\"`", choices[i].name);
  }
  return out;
}

std::string bounds_text(const Bounds& b) {
  if (!b.checked) return "";
  if (std::isinf(b.hi)) return fmt::format("{} {}", b.lo_open ? ">" : "≥", b.lo);
  return fmt::format("[{}, {}]", b.lo, b.hi);
}

template <class S>
std::string type_text(const Setting<S>& s) {
  if (s.number || s.optional_number) return "number";
  if (s.integer) return "integer";
  if (s.boolean) return "true/false";
  if (s.text) return "string";
  if (s.numbers) return "array of numbers";
  return quoted_choices(s.choices);
}

template <class S>
std::string default_text(const Setting<S>& s) {
  const S d{};
  if (s.number) return fmt::format("{}", d.*s.number);
  if (s.optional_number) return (d.*s.optional_number) ? fmt::format("{}", *(d.*s.optional_number)) : "absent";
  if (s.integer) return fmt::format("{}", d.*s.integer);
  if (s.boolean) return (d.*s.boolean) ? "true" : "false";
  if (s.text) return fmt::format("`\"{}\"`", d.*s.text);
  if (s.numbers) return fmt::format("[{}]", fmt::join(d.*s.numbers, ", "));
  return fmt::format("`\"{}\"`", s.choices[static_cast<std::size_t>(s.choice.get(d))].name);
}

template <class S>
std::string search_text(const Setting<S>& s) {
  if (s.search_rank == 0) return "";
  const std::string_view key = s.search_key.empty() ? s.key : s.search_key;
  return fmt::format("`{}`{}", key, s.boolean || !s.choices.empty() ? " (0 or 1)" : "");
}

template <class S>
void table_markdown(std::string& out, const SettingTable<S>& table) {
  out += table.name.empty()          ? "\n### The top level\n\n"
         : table.name == "resources" ? "\n### `[[resources]]`\n\n"
                                     : fmt::format("\n### `[{}]`\n\n", table.name);
  out += fmt::format("{}\n\n", table.doc);
  out += "| key | type | unit | default | allowed | searched as | what it is, and its source |\n";
  out += "|---|---|---|---|---|---|---|\n";
  for (const Setting<S>& s : table.settings) {
    std::string allowed = bounds_text(s.bounds);
    if (!s.bound_note.empty()) allowed += (allowed.empty() ? "" : "; ") + std::string(s.bound_note);
    if (s.step_time) allowed += (allowed.empty() ? "" : "; ") + std::string("whole control steps");
    out += fmt::format("| `{}` | {} | {} | {} | {} | {} | {} |\n", s.key, type_text(s), s.unit, default_text(s),
                       allowed, search_text(s), s.doc);
  }
}

}  // namespace

std::string settings_markdown() {
  std::string out =
      "Generated from the declarations in `sim/settings.cpp` (`swarmtune parameters --markdown`); edit them, "
      "not this text. A default is the struct's in `sim/scenario.h`. \"allowed\" is what `validate()` "
      "accepts; every number must also be finite. \"searched as\" is the name a `[[parameters]]` entry or "
      "`--set` gives it (`sim::setting_keys()`).\n";
  table_markdown(out, scenario_settings());
  table_markdown(out, resource_settings());
  table_markdown(out, controller_settings());
  table_markdown(out, robot_settings());
  table_markdown(out, sensor_settings());
  return out;
}

std::string with_generated_block(std::string_view doc, std::string_view block, const std::string& source) {
  const std::size_t begin = doc.find(kSettingsBegin);
  const std::size_t end = doc.find(kSettingsEnd);
  if (begin == std::string_view::npos || end == std::string_view::npos || end < begin)
    throw std::invalid_argument(
        fmt::format("{}: no '{}' ... '{}' markers, in that order", source, kSettingsBegin, kSettingsEnd));
  // A blank line on each side of the block, so that Markdown ends its last table before the marker.
  std::string out(doc.substr(0, begin + kSettingsBegin.size()));
  out += "\n\n";
  out += block;
  out += "\n";
  out += doc.substr(end);
  return out;
}

}  // namespace swarmtune::sim
