#include "sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include "sim/io.h"
#include "sim/readings.h"
#include "sim/settings.h"
#include "sim/steps.h"

namespace swarmtune::sim {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& allowed) {
  throw std::invalid_argument(fmt::format("{} = {}: {}", field, value, allowed));
}

std::string num(double v) { return fmt::format("{}", v); }

constexpr double kMaxArenaInBodies = 1000.0;
constexpr std::size_t kMaxTraceBytes = std::size_t{1} << 30;  // 1 GiB

void require_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, num(v), "must be a finite number");
}
void require_non_negative(const std::string& field, double v) {
  require_finite(field, v);
  if (v < 0.0) fail(field, num(v), "must be >= 0");
}
void require_range(const std::string& field, double v, double lo, double hi) {
  require_finite(field, v);
  if (v < lo || v > hi) fail(field, num(v), fmt::format("must be in [{}, {}]", lo, hi));
}

// ---- TOML reading: every key consumed is checked off; any left over is unknown. ----

class TableReader {
 public:
  TableReader(const toml::table& table, std::string prefix) : table_(table), prefix_(std::move(prefix)) {}

  std::string field(std::string_view key) const {
    return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
  }

  const toml::node* take(std::string_view key) {
    seen_.insert(std::string(key));
    return table_.get(key);
  }

  void number(std::string_view key, double& out) {
    const toml::node* node = take(key);
    if (!node) return;
    if (auto v = node->value<double>(); v && (node->is_floating_point() || node->is_integer())) {
      out = toml_number(*v);
      return;
    }
    fail(field(key), describe(*node), "must be a number");
  }

  void optional_number(std::string_view key, std::optional<double>& out) {
    if (!table_.contains(key)) {
      take(key);
      return;
    }
    double v = 0.0;
    number(key, v);
    out = v;
  }

  void integer(std::string_view key, int& out) {
    const toml::node* node = take(key);
    if (!node) return;
    if (node->is_integer()) {
      const auto v = *node->value<std::int64_t>();
      if (v < -1'000'000'000 || v > 1'000'000'000) fail(field(key), std::to_string(v), "out of range");
      out = static_cast<int>(v);
      return;
    }
    if (node->is_floating_point()) {
      const double v = *node->value<double>();
      fail(field(key), num(v), "must be a whole number");
    }
    fail(field(key), describe(*node), "must be a whole number");
  }

  void boolean(std::string_view key, bool& out) {
    const toml::node* node = take(key);
    if (!node) return;
    if (!node->is_boolean()) fail(field(key), describe(*node), "must be true or false");
    out = *node->value<bool>();
  }

  void string(std::string_view key, std::string& out) {
    const toml::node* node = take(key);
    if (!node) return;
    if (!node->is_string()) fail(field(key), describe(*node), "must be a string");
    out = *node->value<std::string>();
  }

  void number_array(std::string_view key, std::vector<double>& out) {
    const toml::node* node = take(key);
    if (!node) return;
    const toml::array* array = node->as_array();
    if (!array) fail(field(key), describe(*node), "must be an array of numbers");
    out.clear();
    for (std::size_t i = 0; i < array->size(); ++i) {
      const toml::node& item = *array->get(i);
      auto v = item.value<double>();
      if (!v || !(item.is_floating_point() || item.is_integer()))
        fail(fmt::format("{}[{}]", field(key), i), describe(item), "must be a number");
      out.push_back(toml_number(*v));
    }
  }

  const toml::table* subtable(std::string_view key) {
    const toml::node* node = take(key);
    if (!node) return nullptr;
    if (!node->is_table()) fail(field(key), describe(*node), "must be a table");
    return node->as_table();
  }

  void reject_unknown() const {
    for (const auto& [key, node] : table_) {
      if (!seen_.contains(std::string(key.str())))
        fail(field(key.str()), describe(node),
             "unknown key" + did_you_mean(key.str(), std::vector<std::string>(seen_.begin(), seen_.end())));
    }
  }

  static std::string describe(const toml::node& node) {
    if (node.is_table()) return "(a table)";
    if (node.is_array()) return "(an array)";
    std::ostringstream os;
    node.visit([&os](const auto& v) {
      if constexpr (toml::is_string<decltype(v)>) os << '"' << v.get() << '"';
      else if constexpr (toml::is_boolean<decltype(v)>) os << (v.get() ? "true" : "false");
      else if constexpr (toml::is_value<decltype(v)>) os << v.get();
    });
    return os.str();
  }

 private:
  const toml::table& table_;
  std::string prefix_;
  std::set<std::string> seen_;
};

// The farthest distance at which the sampled IR response is non-zero: the last sample before
// the one that reads 0 (validate() requires that one).
double last_sensed_distance(const SensorParams& sn) {
  return sn.ir_distance.size() >= 2 ? sn.ir_distance[sn.ir_distance.size() - 2] : 0.0;
}

// A choice's values as the reader's message lists them: "a" (gloss), "b" or "c".
std::string choices_message(std::span<const Choice> choices) {
  std::string out = "must be ";
  for (std::size_t i = 0; i < choices.size(); ++i) {
    if (i > 0) out += i + 1 == choices.size() ? " or " : ", ";
    out += fmt::format("\"{}\"", choices[i].name);
    if (!choices[i].gloss.empty()) out += fmt::format(" ({})", choices[i].gloss);
  }
  return out;
}

// Reads every declared setting of `table` that the TOML table holds into `out`, in declaration
// order; what the file does not name keeps its value.
template <class S>
void read_settings(TableReader& r, const SettingTable<S>& table, S& out) {
  for (const Setting<S>& s : table.settings) {
    if (s.number) r.number(s.key, out.*s.number);
    else if (s.optional_number) r.optional_number(s.key, out.*s.optional_number);
    else if (s.integer) r.integer(s.key, out.*s.integer);
    else if (s.boolean) r.boolean(s.key, out.*s.boolean);
    else if (s.text) r.string(s.key, out.*s.text);
    else if (s.numbers) r.number_array(s.key, out.*s.numbers);
    else {
      std::string name(s.choices[static_cast<std::size_t>(s.choice.get(out))].name);
      r.string(s.key, name);
      std::size_t i = 0;
      while (i < s.choices.size() && s.choices[i].name != name) ++i;
      if (i == s.choices.size()) fail(r.field(s.key), "\"" + name + "\"", choices_message(s.choices));
      s.choice.set(out, static_cast<int>(i));
    }
  }
}

template <class S>
void read_subtable(TableReader& top, const SettingTable<S>& table, S& out) {
  if (const toml::table* t = top.subtable(table.name)) {
    TableReader r(*t, std::string(table.name));
    read_settings(r, table, out);
    r.reject_unknown();
  }
}

Scenario from_table(const toml::table& root) {
  Scenario s;
  TableReader top(root, "");
  // A named set of readings first (sim/readings.h), so that the file's own keys override it.
  if (root.contains("readings")) {
    std::string readings;
    top.string("readings", readings);
    if (!find_readings_preset(readings)) fail("readings", "\"" + readings + "\"", "must be one of " + readings_names());
    apply_readings(s, readings);
  }
  read_settings(top, scenario_settings(), s);

  if (const toml::node* node = top.take("resources")) {
    const toml::array* array = node->as_array();
    if (!array) fail("resources", TableReader::describe(*node), "must be an array of tables ([[resources]])");
    for (std::size_t i = 0; i < array->size(); ++i) {
      const toml::table* t = array->get(i)->as_table();
      const std::string prefix = fmt::format("resources[{}]", i);
      if (!t) fail(prefix, TableReader::describe(*array->get(i)), "must be a table");
      TableReader r(*t, prefix);
      Resource res;
      read_settings(r, resource_settings(), res);
      r.reject_unknown();
      s.resources.push_back(res);
    }
  }
  read_subtable(top, controller_settings(), s.controller);
  read_subtable(top, robot_settings(), s.robot);
  read_subtable(top, sensor_settings(), s.sensors);
  top.reject_unknown();
  return s;
}

// The declared bounds of one table's settings: every number finite, then within its Bounds;
// a choice one of its values. validate() runs these before its cross-setting checks.
template <class S>
void check_settings(const std::string& prefix, const SettingTable<S>& table, const S& v) {
  for (const Setting<S>& s : table.settings) {
    // The value as the message shows it and what is allowed, set only when the check fails (the
    // field's name is built then too: validate() runs on every evaluation's scenario).
    std::string value, allowed;
    const Bounds& b = s.bounds;
    if (s.integer) {
      const int x = v.*s.integer;
      if (b.checked && (x < b.lo || (b.lo_open && x == b.lo)))
        value = std::to_string(x), allowed = fmt::format("must be {} {}", b.lo_open ? ">" : ">=", b.lo);
      else if (b.checked && x > b.hi) value = std::to_string(x), allowed = fmt::format("must be <= {}", b.hi);
    } else if (!s.choices.empty()) {
      const int x = s.choice.get(v);
      if (x < 0 || x >= static_cast<int>(s.choices.size())) {
        value = std::to_string(x), allowed = "must be ";
        for (std::size_t i = 0; i < s.choices.size(); ++i)
          allowed += (i == 0 ? "" : i + 1 == s.choices.size() ? " or " : ", ") + std::string(s.choices[i].name);
      }
    } else if (s.number || (s.optional_number && (v.*s.optional_number))) {
      const double x = s.number ? v.*s.number : *(v.*s.optional_number);
      if (!std::isfinite(x)) allowed = "must be a finite number";
      else if (!b.checked) continue;
      else if (std::isinf(b.hi) && b.lo_open && !(x > b.lo)) allowed = fmt::format("must be > {}", b.lo);
      else if (std::isinf(b.hi) && !b.lo_open && x < b.lo) allowed = fmt::format("must be >= {}", b.lo);
      else if (!std::isinf(b.hi) && (x < b.lo || x > b.hi || (b.lo_open && x == b.lo)))
        allowed = fmt::format("must be in [{}, {}]", b.lo, b.hi);
      if (!allowed.empty()) value = num(x);
    }
    if (!allowed.empty()) fail(prefix.empty() ? std::string(s.key) : prefix + "." + std::string(s.key), value, allowed);
  }
}

}  // namespace

int robots_that_fit(double reach, double body_radius) {
  // Most robots that random sequential placement fills without stalling: robot discs may cover
  // at most this share of the disc their centres can reach (the 2-D random-packing limit is
  // ≈ 0.547).
  constexpr double kMaxCoverage = 0.35;
  if (!(reach > 0.0) || !(body_radius > 0.0)) return 0;
  const double fit = std::floor(kMaxCoverage * reach * reach / (body_radius * body_radius));
  return fit >= static_cast<double>(std::numeric_limits<int>::max()) ? std::numeric_limits<int>::max()
                                                                     : static_cast<int>(fit);
}

void validate(const Scenario& s) {
  // Each setting's own bounds first (sim/settings.cpp), so that the checks below, which relate
  // settings, see values that are each in range.
  check_settings("", scenario_settings(), s);
  check_settings("robot", robot_settings(), s.robot);
  for (std::size_t i = 0; i < s.resources.size(); ++i)
    check_settings(fmt::format("resources[{}]", i), resource_settings(), s.resources[i]);
  check_settings("controller", controller_settings(), s.controller);
  check_settings("sensors", sensor_settings(), s.sensors);

  if (s.sample_period < s.control_step)
    fail("sample_period", num(s.sample_period), fmt::format("must be >= control_step ({})", s.control_step));
  // Every time in the scenario is counted in control steps, so it must be a whole number of them.
  // checked_steps first: a time must also fit the controller's step counters.
  const auto whole_steps = [&s](const std::string& field, double seconds) {
    checked_steps(field, seconds, s.control_step);
    const double steps = seconds / s.control_step;
    if (std::fabs(steps - std::round(steps)) > 1e-6 * std::max(1.0, steps))
      fail(field, num(seconds), fmt::format("must be a whole number of control steps ({} s)", s.control_step));
  };
  {
    // simulate() reserves the whole occupancy trace up front: a time and 1 + resources counts
    // (doubles) per sample.
    const double samples = std::floor(s.duration / s.sample_period) + 1.0;
    const double bytes = samples * 8.0 * static_cast<double>(s.resources.size() + 2);
    if (bytes > static_cast<double>(kMaxTraceBytes))
      fail("duration", num(s.duration),
           fmt::format("the occupancy trace would need {:.3g} GB up front ({:.4g} samples every sample_period = {} s, "
                       "{} columns); at most 1 GiB: shorten duration or lengthen sample_period",
                       bytes / 1e9, samples, s.sample_period, s.resources.size() + 1));
  }
  for (const Setting<Scenario>& setting : scenario_settings().settings)
    if (setting.step_time) whole_steps(std::string(setting.key), s.*setting.number);
  // A period past the end leaves one sample, at t = 0: a run nobody can score (fitness 0 that
  // looks valid).
  if (s.sample_period > s.duration)
    fail("sample_period", num(s.sample_period), fmt::format("must be <= duration ({} s)", s.duration));
  if (s.resources.size() > 127)
    fail("resources", fmt::format("({} resources)", s.resources.size()), "at most 127 resources");

  const RobotParams& rb = s.robot;
  if (rb.wheel_base > 2.0 * rb.body_radius)
    fail("robot.wheel_base", num(rb.wheel_base),
         fmt::format("must be <= the body diameter ({})", 2.0 * rb.body_radius));
  if (rb.cruise_speed > rb.max_wheel_speed)
    fail("robot.cruise_speed", num(rb.cruise_speed),
         fmt::format("must be <= robot.max_wheel_speed ({})", rb.max_wheel_speed));
  if (rb.body_radius >= s.arena_radius)
    fail("robot.body_radius", num(rb.body_radius), fmt::format("must be < arena_radius ({})", s.arena_radius));
  // The neighbour grid has about (arena_radius / body_radius)² cells and the robot counts below
  // are ints: an arena of at most 1000 body radii keeps both small.
  if (s.arena_radius > kMaxArenaInBodies * rb.body_radius)
    fail(
        "arena_radius", num(s.arena_radius),
        fmt::format("must be <= {} × robot.body_radius ({} m)", kMaxArenaInBodies, kMaxArenaInBodies * rb.body_radius));
  // The swept-disc contact test and the sensing skip assume a step moves a robot less than its
  // own radius (and keeps every product of speeds finite).
  if (rb.cruise_speed * s.control_step > rb.body_radius)
    fail("robot.cruise_speed", num(rb.cruise_speed),
         fmt::format("must be <= robot.body_radius / control_step ({} m/s): a step may move a robot at most its radius",
                     rb.body_radius / s.control_step));

  const int fit = robots_that_fit(s.arena_radius - rb.body_radius, rb.body_radius);
  if (s.robots > fit)
    fail("robots", std::to_string(s.robots),
         fmt::format("more robots than fit: at most {} robots of body_radius {} m in arena_radius {} m", fit,
                     rb.body_radius, s.arena_radius));

  int targets = 0;
  for (std::size_t i = 0; i < s.resources.size(); ++i) {
    const Resource& r = s.resources[i];
    const std::string p = fmt::format("resources[{}]", i);
    if (r.radius >= s.arena_radius)
      fail(p + ".radius", num(r.radius), fmt::format("must be < arena_radius ({})", s.arena_radius));
    if (r.x.has_value() != r.y.has_value())
      fail(p + (r.x ? ".y" : ".x"), "(missing)", "give both x and y, or neither for random placement");
    if (r.x) {
      const double reach_r = std::hypot(*r.x, *r.y) + r.radius;
      if (reach_r > s.arena_radius + 1e-12)
        fail(p, fmt::format("(x {}, y {}, radius {})", *r.x, *r.y, r.radius),
             fmt::format("resource outside the arena: must lie fully inside arena_radius {}", s.arena_radius));
      for (std::size_t j = 0; j < i; ++j) {
        const Resource& o = s.resources[j];
        if (!o.x) continue;
        if (std::hypot(*r.x - *o.x, *r.y - *o.y) < r.radius + o.radius)
          fail(p, fmt::format("(x {}, y {}, radius {})", *r.x, *r.y, r.radius),
               fmt::format("overlaps resources[{}]: resources must not overlap", j));
      }
    }
    for (const Setting<Resource>& setting : resource_settings().settings)
      if (setting.step_time) whole_steps(p + "." + std::string(setting.key), r.*setting.number);
    if (r.target) ++targets;
  }
  if (targets > 1)
    fail("resources.target", std::to_string(targets) + " targets", "at most one resource may be the target");
  // Random placement must be possible at all: the resources' discs (with the gap) must fit.
  double area = 0.0;
  for (const Resource& r : s.resources) area += (r.radius + s.placement_gap) * (r.radius + s.placement_gap);
  if (area > 0.6 * s.arena_radius * s.arena_radius)
    fail("resources", fmt::format("(total radius² {:.3g} m²)", area),
         fmt::format("resources too large to place without overlap in arena_radius {}", s.arena_radius));

  const ControllerParams& c = s.controller;
  if (c.decision_period < s.control_step)
    fail("controller.decision_period", num(c.decision_period),
         fmt::format("must be >= control_step ({})", s.control_step));
  checked_steps("controller.mean_run_duration", c.mean_run_duration, s.control_step);
  if (c.avoid_duration > c.decision_period)
    fail("controller.avoid_duration", num(c.avoid_duration),
         fmt::format("must be <= controller.decision_period ({})", c.decision_period));
  for (const Setting<ControllerParams>& setting : controller_settings().settings)
    if (setting.step_time) whole_steps("controller." + std::string(setting.key), c.*setting.number);
  if (c.avoid_angle_max_deg < c.avoid_angle_min_deg)
    fail("controller.avoid_angle_max_deg", num(c.avoid_angle_max_deg),
         fmt::format("must be >= controller.avoid_angle_min_deg ({})", c.avoid_angle_min_deg));

  const SensorParams& sn = s.sensors;
  if (sn.ir_distance.size() < 2)
    fail("sensors.ir_distance", fmt::format("({} values)", sn.ir_distance.size()), "needs at least 2 samples");
  if (sn.ir_reading.size() != sn.ir_distance.size())
    fail("sensors.ir_reading", fmt::format("({} values)", sn.ir_reading.size()),
         fmt::format("must have as many values as sensors.ir_distance ({})", sn.ir_distance.size()));
  for (std::size_t i = 0; i < sn.ir_distance.size(); ++i) {
    require_non_negative(fmt::format("sensors.ir_distance[{}]", i), sn.ir_distance[i]);
    require_non_negative(fmt::format("sensors.ir_reading[{}]", i), sn.ir_reading[i]);
    if (i > 0 && !(sn.ir_distance[i] > sn.ir_distance[i - 1]))
      fail(fmt::format("sensors.ir_distance[{}]", i), num(sn.ir_distance[i]), "distances must increase strictly");
  }
  // The controller bounds readings by the response at the nearest possible distance, which
  // needs a response that never rises with distance and fades to 0 at the last sample.
  for (std::size_t i = 1; i < sn.ir_reading.size(); ++i)
    if (sn.ir_reading[i] > sn.ir_reading[i - 1])
      fail(fmt::format("sensors.ir_reading[{}]", i), num(sn.ir_reading[i]), "readings must not rise with distance");
  if (sn.ir_reading.back() != 0.0)
    fail(fmt::format("sensors.ir_reading[{}]", sn.ir_reading.size() - 1), num(sn.ir_reading.back()),
         "the last reading must be 0 (the response fades out)");
  if (sn.ir_distance.front() != 0.0) fail("sensors.ir_distance[0]", num(sn.ir_distance.front()), "must be 0 (contact)");
  // The response is tabulated every 0.5 mm up to the last distance (sim::IrResponse): a range
  // within the arena's own bound (1000 body radii) keeps that table under a megabyte.
  if (!(sn.ir_distance.back() <= kMaxArenaInBodies * rb.body_radius))
    fail(fmt::format("sensors.ir_distance[{}]", sn.ir_distance.size() - 1), num(sn.ir_distance.back()),
         fmt::format("the sensing range must be <= {} × robot.body_radius ({} m)", kMaxArenaInBodies,
                     kMaxArenaInBodies * rb.body_radius));
  require_range("sensors.ground_offset", sn.ground_offset, 0.0, rb.body_radius);
  // A collision is something the robot senses: no farther than its proximity sensors reach.
  require_range("controller.count_range", c.count_range, 0.0, last_sensed_distance(sn));
  if (c.count_range > 0.0) {
    // The simulator keeps who is in range in a fixed list per robot (World::contact_slots).
    const double reach = 2.0 * rb.body_radius + c.count_range + rb.body_radius;
    const double slots = std::floor(reach * reach / (rb.body_radius * rb.body_radius)) + 1.0;
    if (slots > 64.0)
      fail("controller.count_range", num(c.count_range),
           fmt::format("up to {} robots of body_radius {} m fit within that range; at most 63: must be <= {:.4g} m",
                       slots - 1.0, rb.body_radius, (std::sqrt(63.0) - 3.0) * rb.body_radius));
  }
}

namespace {

toml::table parse_root(std::string_view toml_text, const std::string& source) {
  try {
    return toml::parse(toml_text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    const std::string what = one_line(e.description());
    throw std::invalid_argument(
        fmt::format("scenario '{}': line {}, column {}: {}", source, where.line, where.column, what));
  }
}

Scenario scenario_from(const toml::table& root, const std::string& source) {
  try {
    Scenario s = from_table(root);
    validate(s);
    return s;
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("scenario '{}': {}", source, e.what()));
  }
}

}  // namespace

Scenario parse_scenario(std::string_view toml_text, const std::string& source) {
  return scenario_from(parse_root(toml_text, source), source);
}

Scenario load_scenario(const std::string& path) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::exception& e) {
    throw std::invalid_argument(fmt::format("scenario file '{}' cannot be read: {}", path, e.what()));
  }
  // A file with no keys at all is a mistake (a wrong path, a truncated copy), not a request for
  // the defaults with no resources.
  const toml::table root = parse_root(text, path);
  if (root.empty())
    throw std::invalid_argument(
        fmt::format("scenario '{}': the file holds no keys; a scenario needs at least its [[resources]]", path));
  return scenario_from(root, path);
}

namespace {

// One setting's value as scenario_to_toml writes it ({} prints the shortest representation that
// reads back exactly).
template <class S>
std::string toml_value(const Setting<S>& s, const S& v) {
  if (s.number) return fmt::format("{}", v.*s.number);
  if (s.optional_number) return fmt::format("{}", *(v.*s.optional_number));
  if (s.integer) return fmt::format("{}", v.*s.integer);
  if (s.boolean) return fmt::format("{}", v.*s.boolean);
  if (s.text) return toml_string(v.*s.text);
  if (s.numbers) return fmt::format("[{}]", fmt::join(v.*s.numbers, ", "));
  return fmt::format("\"{}\"", s.choices[static_cast<std::size_t>(s.choice.get(v))].name);
}

template <class S>
bool differs_from_default(const Setting<S>& s, const S& v) {
  const S d{};
  if (s.number) return v.*s.number != d.*s.number;
  if (s.optional_number) return v.*s.optional_number != d.*s.optional_number;
  if (s.integer) return v.*s.integer != d.*s.integer;
  if (s.boolean) return v.*s.boolean != d.*s.boolean;
  if (s.text) return v.*s.text != d.*s.text;
  if (s.numbers) return v.*s.numbers != d.*s.numbers;
  return s.choice.get(v) != s.choice.get(d);
}

// Every setting of `table` as `key = value` lines, in declaration order. An absent optional is
// not written; the settings marked written_if_any_differs only when one of them differs from
// the default. A file comment starts at column 23 + the value's length (the layout of the
// files written before the table existed).
template <class S>
void write_settings(std::string& out, const SettingTable<S>& table, const S& v) {
  bool any_differs = false;
  for (const Setting<S>& s : table.settings)
    if (s.written_if_any_differs && differs_from_default(s, v)) any_differs = true;
  for (const Setting<S>& s : table.settings) {
    if (s.written_if_any_differs && !any_differs) continue;
    if (s.optional_number && !(v.*s.optional_number)) continue;
    out += fmt::format("{} = {}", s.key, toml_value(s, v));
    if (!s.file_comment.empty())
      out += fmt::format("{}# {}", std::string(s.key.size() < 20 ? 20 - s.key.size() : 1, ' '), s.file_comment);
    out += "\n";
  }
}

}  // namespace

std::string scenario_to_toml(const Scenario& s) {
  // Written by hand rather than through toml++ so the key order matches docs/parameters.md's tables and
  // every number round-trips; the order and the comments are the declarations' (sim/settings.cpp).
  std::string out;
  write_settings(out, scenario_settings(), s);
  for (const Resource& r : s.resources) {
    out += "\n[[resources]]\n";
    write_settings(out, resource_settings(), r);
  }
  out += "\n[controller]\n";
  write_settings(out, controller_settings(), s.controller);
  out += "\n[robot]\n";
  write_settings(out, robot_settings(), s.robot);
  out += "\n[sensors]\n";
  write_settings(out, sensor_settings(), s.sensors);
  return out;
}

Scenario figure4a_scenario() {
  Scenario s;
  s.name = "fig4a";
  Resource target;
  target.radius = 0.25;
  target.target = true;
  Resource large;
  large.radius = 0.45;
  s.resources = {target, large};
  return s;
}

namespace {

// One searchable setting (search_rank > 0 in sim/settings.cpp) as the scenario's number: a
// number as it is, a switch (a boolean or a two-choice setting) as 0 or 1.
struct SettingSlot {
  std::string_view key;
  int rank = 0;
  bool is_switch = false;
  bool step_time = false;
  std::function<double(const Scenario&)> get;
  std::function<void(Scenario&, double)> set;  // a switch: value is 0 or 1
};

template <class S>
void add_slots(std::vector<SettingSlot>& slots, const SettingTable<S>& table, S Scenario::*part) {
  for (const Setting<S>& setting : table.settings) {
    if (setting.search_rank == 0) continue;
    const Setting<S>* d = &setting;  // the tables are static: the pointer outlives the slots
    SettingSlot slot;
    slot.key = d->search_key.empty() ? d->key : d->search_key;
    slot.rank = d->search_rank;
    slot.step_time = d->step_time;
    if (d->number) {
      slot.get = [d, part](const Scenario& s) { return (s.*part).*(d->number); };
      slot.set = [d, part](Scenario& s, double v) { (s.*part).*(d->number) = v; };
    } else if (d->boolean) {
      slot.is_switch = true;
      slot.get = [d, part](const Scenario& s) { return (s.*part).*(d->boolean) ? 1.0 : 0.0; };
      slot.set = [d, part](Scenario& s, double v) { (s.*part).*(d->boolean) = v == 1.0; };
    } else if (d->choices.size() == 2) {
      slot.is_switch = true;
      slot.get = [d, part](const Scenario& s) { return static_cast<double>(d->choice.get(s.*part)); };
      slot.set = [d, part](Scenario& s, double v) { d->choice.set(s.*part, v == 1.0 ? 1 : 0); };
    } else {
      throw std::logic_error(fmt::format("setting {} cannot be searched: not a number or a switch", d->key));
    }
    slots.push_back(std::move(slot));
  }
}

const std::vector<SettingSlot>& setting_slots() {
  static const std::vector<SettingSlot> slots = [] {
    std::vector<SettingSlot> out;
    add_slots(out, controller_settings(), &Scenario::controller);
    add_slots(out, sensor_settings(), &Scenario::sensors);
    add_slots(out, robot_settings(), &Scenario::robot);
    std::sort(out.begin(), out.end(), [](const SettingSlot& a, const SettingSlot& b) { return a.rank < b.rank; });
    return out;
  }();
  return slots;
}

const SettingSlot* find_slot(std::string_view key) {
  for (const SettingSlot& slot : setting_slots())
    if (slot.key == key) return &slot;
  return nullptr;
}

const SettingSlot& slot_of(std::string_view key) {
  const SettingSlot* slot = find_slot(key);
  if (!slot) throw std::invalid_argument(fmt::format("'{}' is not a scenario setting", key));
  return *slot;
}

}  // namespace

const std::vector<std::string_view>& setting_keys() {
  static const std::vector<std::string_view> keys = [] {
    std::vector<std::string_view> out;
    for (const SettingSlot& slot : setting_slots()) out.push_back(slot.key);
    return out;
  }();
  return keys;
}

bool is_setting_key(std::string_view key) { return find_slot(key) != nullptr; }

bool is_switch_key(std::string_view key) {
  const SettingSlot* slot = find_slot(key);
  return slot && slot->is_switch;
}

bool is_step_time_key(std::string_view key) {
  const SettingSlot* slot = find_slot(key);
  return slot && slot->step_time;
}

void apply_setting(Scenario& scenario, std::string_view key, double value) {
  const SettingSlot& slot = slot_of(key);
  if (slot.is_switch && value != 0.0 && value != 1.0)
    throw std::invalid_argument(fmt::format("{} = {}: a switch, must be 0 or 1", key, value));
  slot.set(scenario, value);
}

double setting_value(const Scenario& scenario, std::string_view key) { return slot_of(key).get(scenario); }

}  // namespace swarmtune::sim
