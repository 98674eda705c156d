#include "sim/scenario.h"

#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <toml++/toml.h>

#include "sim/io.h"
#include "sim/readings.h"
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
void require_positive(const std::string& field, double v) {
  require_finite(field, v);
  if (!(v > 0.0)) fail(field, num(v), "must be > 0");
}
void require_non_negative(const std::string& field, double v) {
  require_finite(field, v);
  if (v < 0.0) fail(field, num(v), "must be >= 0");
}
void require_range(const std::string& field, double v, double lo, double hi) {
  require_finite(field, v);
  if (v < lo || v > hi) fail(field, num(v), fmt::format("must be in [{}, {}]", lo, hi));
}

const char* to_string(DensityMode mode) { return mode == DensityMode::events_max ? "events_max" : "fixed_reference"; }
const char* to_string(LeaveUnit unit) { return unit == LeaveUnit::per_second ? "second" : "decision"; }
const char* to_string(Placement p) { return p == Placement::outside_resources ? "outside_resources" : "anywhere"; }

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
  top.string("name", s.name);
  top.integer("robots", s.robots);
  top.number("arena_radius", s.arena_radius);
  top.number("duration", s.duration);
  top.number("control_step", s.control_step);
  top.number("sample_period", s.sample_period);
  top.number("placement_gap", s.placement_gap);
  std::string placement = to_string(s.initial_placement);
  top.string("initial_placement", placement);
  if (placement == "outside_resources") s.initial_placement = Placement::outside_resources;
  else if (placement == "anywhere") s.initial_placement = Placement::anywhere;
  else fail("initial_placement", "\"" + placement + "\"", "must be \"outside_resources\" or \"anywhere\"");

  if (const toml::node* node = top.take("resources")) {
    const toml::array* array = node->as_array();
    if (!array) fail("resources", TableReader::describe(*node), "must be an array of tables ([[resources]])");
    for (std::size_t i = 0; i < array->size(); ++i) {
      const toml::table* t = array->get(i)->as_table();
      const std::string prefix = fmt::format("resources[{}]", i);
      if (!t) fail(prefix, TableReader::describe(*array->get(i)), "must be a table");
      TableReader r(*t, prefix);
      Resource res;
      r.number("radius", res.radius);
      r.optional_number("x", res.x);
      r.optional_number("y", res.y);
      r.boolean("target", res.target);
      r.number("appears_at", res.appears_at);
      r.reject_unknown();
      s.resources.push_back(res);
    }
  }

  if (const toml::table* t = top.subtable("controller")) {
    TableReader c(*t, "controller");
    c.number("theta", s.controller.theta);
    c.number("rho", s.controller.rho);
    c.number("decision_period", s.controller.decision_period);
    c.number("mean_run_duration", s.controller.mean_run_duration);
    c.number("avoid_duration", s.controller.avoid_duration);
    c.number("back_timeout", s.controller.back_timeout);
    std::string density = to_string(s.controller.density);
    c.string("density", density);
    if (density == "events_max") s.controller.density = DensityMode::events_max;
    else if (density == "fixed_reference") s.controller.density = DensityMode::fixed_reference;
    else fail("controller.density", "\"" + density + "\"", "must be \"events_max\" or \"fixed_reference\"");
    c.number("c_ref", s.controller.c_ref);
    std::string unit = to_string(s.controller.leave_unit);
    c.string("leave_unit", unit);
    if (unit == "decision") s.controller.leave_unit = LeaveUnit::per_decision;
    else if (unit == "second") s.controller.leave_unit = LeaveUnit::per_second;
    else
      fail("controller.leave_unit", "\"" + unit + "\"",
           "must be \"decision\" (Q per decision) or \"second\" (Q per second)");
    c.number("count_range", s.controller.count_range);
    c.boolean("count_walls", s.controller.count_walls);
    c.number("avoid_angle_min_deg", s.controller.avoid_angle_min_deg);
    c.number("avoid_angle_max_deg", s.controller.avoid_angle_max_deg);
    c.reject_unknown();
  }
  if (const toml::table* t = top.subtable("robot")) {
    TableReader r(*t, "robot");
    r.number("body_radius", s.robot.body_radius);
    r.number("wheel_base", s.robot.wheel_base);
    r.number("max_wheel_speed", s.robot.max_wheel_speed);
    r.number("cruise_speed", s.robot.cruise_speed);
    r.reject_unknown();
  }
  if (const toml::table* t = top.subtable("sensors")) {
    TableReader r(*t, "sensors");
    r.number_array("ir_distance", s.sensors.ir_distance);
    r.number_array("ir_reading", s.sensors.ir_reading);
    r.number("ir_noise", s.sensors.ir_noise);
    r.number("ir_aperture_deg", s.sensors.ir_aperture_deg);
    r.number("ir_threshold", s.sensors.ir_threshold);
    r.number("ground_offset", s.sensors.ground_offset);
    r.reject_unknown();
  }
  top.reject_unknown();
  return s;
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
  if (s.robots < 1) fail("robots", std::to_string(s.robots), "must be >= 1");
  require_positive("arena_radius", s.arena_radius);
  require_positive("duration", s.duration);
  require_range("control_step", s.control_step, 1e-4, 1.0);
  if (!(s.control_step > 0.0)) fail("control_step", num(s.control_step), "must be > 0");
  require_positive("sample_period", s.sample_period);
  if (s.sample_period < s.control_step)
    fail("sample_period", num(s.sample_period), fmt::format("must be >= control_step ({})", s.control_step));
  require_non_negative("placement_gap", s.placement_gap);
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
  whole_steps("duration", s.duration);
  whole_steps("sample_period", s.sample_period);
  // A period past the end leaves one sample, at t = 0: a run nobody can score (fitness 0 that
  // looks valid).
  if (s.sample_period > s.duration)
    fail("sample_period", num(s.sample_period), fmt::format("must be <= duration ({} s)", s.duration));
  if (s.resources.size() > 127)
    fail("resources", fmt::format("({} resources)", s.resources.size()), "at most 127 resources");

  const RobotParams& rb = s.robot;
  require_positive("robot.body_radius", rb.body_radius);
  require_positive("robot.wheel_base", rb.wheel_base);
  if (rb.wheel_base > 2.0 * rb.body_radius)
    fail("robot.wheel_base", num(rb.wheel_base),
         fmt::format("must be <= the body diameter ({})", 2.0 * rb.body_radius));
  require_positive("robot.max_wheel_speed", rb.max_wheel_speed);
  require_positive("robot.cruise_speed", rb.cruise_speed);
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
    require_positive(p + ".radius", r.radius);
    if (r.radius >= s.arena_radius)
      fail(p + ".radius", num(r.radius), fmt::format("must be < arena_radius ({})", s.arena_radius));
    require_non_negative(p + ".appears_at", r.appears_at);
    if (r.x.has_value() != r.y.has_value())
      fail(p + (r.x ? ".y" : ".x"), "(missing)", "give both x and y, or neither for random placement");
    if (r.x) {
      require_finite(p + ".x", *r.x);
      require_finite(p + ".y", *r.y);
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
    whole_steps(p + ".appears_at", r.appears_at);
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
  require_range("controller.theta", c.theta, 0.0, 1.0);
  require_non_negative("controller.rho", c.rho);
  require_positive("controller.decision_period", c.decision_period);
  if (c.decision_period < s.control_step)
    fail("controller.decision_period", num(c.decision_period),
         fmt::format("must be >= control_step ({})", s.control_step));
  require_positive("controller.mean_run_duration", c.mean_run_duration);
  checked_steps("controller.mean_run_duration", c.mean_run_duration, s.control_step);
  require_positive("controller.avoid_duration", c.avoid_duration);
  if (c.avoid_duration > c.decision_period)
    fail("controller.avoid_duration", num(c.avoid_duration),
         fmt::format("must be <= controller.decision_period ({})", c.decision_period));
  require_positive("controller.back_timeout", c.back_timeout);
  whole_steps("controller.decision_period", c.decision_period);
  whole_steps("controller.avoid_duration", c.avoid_duration);
  whole_steps("controller.back_timeout", c.back_timeout);
  require_positive("controller.c_ref", c.c_ref);
  if (c.leave_unit != LeaveUnit::per_decision && c.leave_unit != LeaveUnit::per_second)
    fail("controller.leave_unit", std::to_string(static_cast<int>(c.leave_unit)), "must be decision or second");
  require_range("controller.avoid_angle_min_deg", c.avoid_angle_min_deg, 0.0, 180.0);
  require_range("controller.avoid_angle_max_deg", c.avoid_angle_max_deg, 0.0, 180.0);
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
  require_non_negative("sensors.ir_noise", sn.ir_noise);
  require_range("sensors.ir_aperture_deg", sn.ir_aperture_deg, 1.0, 90.0);
  require_positive("sensors.ir_threshold", sn.ir_threshold);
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

std::string scenario_to_toml(const Scenario& s) {
  // Written by hand rather than through toml++ so the key order matches DESIGN.md's example and
  // every number round-trips ({} prints the shortest representation that reads back exactly).
  std::string out;
  out += fmt::format("name = {}\n", toml_string(s.name));
  out += fmt::format("robots = {}\n", s.robots);
  out += fmt::format("arena_radius = {}        # m\n", s.arena_radius);
  out += fmt::format("duration = {}            # s\n", s.duration);
  out += fmt::format("control_step = {}        # s\n", s.control_step);
  out += fmt::format("sample_period = {}       # s, occupancy trace\n", s.sample_period);
  out += fmt::format("placement_gap = {}       # m, least gap between randomly placed resources\n", s.placement_gap);
  out += fmt::format("initial_placement = \"{}\"\n", to_string(s.initial_placement));
  for (const Resource& r : s.resources) {
    out += "\n[[resources]]\n";
    out += fmt::format("radius = {}\n", r.radius);
    if (r.x) out += fmt::format("x = {}\ny = {}\n", *r.x, *r.y);
    out += fmt::format("target = {}\n", r.target);
    out += fmt::format("appears_at = {}\n", r.appears_at);
  }
  const ControllerParams& c = s.controller;
  out += "\n[controller]\n";
  out += fmt::format("theta = {}\nrho = {}\ndecision_period = {}\nmean_run_duration = {}\n", c.theta, c.rho,
                     c.decision_period, c.mean_run_duration);
  out += fmt::format("avoid_duration = {}\nback_timeout = {}\ndensity = \"{}\"\nc_ref = {}\n", c.avoid_duration,
                     c.back_timeout, to_string(c.density), c.c_ref);
  // The readings added for the calibration are written when any differs from the present
  // simulator's, so that every file written on the present simulator keeps its bytes.
  const ControllerParams present;
  if (c.leave_unit != present.leave_unit || c.count_range != present.count_range ||
      c.count_walls != present.count_walls || c.avoid_angle_min_deg != present.avoid_angle_min_deg ||
      c.avoid_angle_max_deg != present.avoid_angle_max_deg)
    out += fmt::format(
        "leave_unit = \"{}\"\ncount_range = {}\ncount_walls = {}\navoid_angle_min_deg = {}\n"
        "avoid_angle_max_deg = {}\n",
        to_string(c.leave_unit), c.count_range, c.count_walls, c.avoid_angle_min_deg, c.avoid_angle_max_deg);
  const RobotParams& r = s.robot;
  out += "\n[robot]\n";
  out += fmt::format("body_radius = {}\nwheel_base = {}\nmax_wheel_speed = {}\ncruise_speed = {}\n", r.body_radius,
                     r.wheel_base, r.max_wheel_speed, r.cruise_speed);
  const SensorParams& sn = s.sensors;
  out += "\n[sensors]\n";
  out += fmt::format("ir_distance = [{}]\n", fmt::join(sn.ir_distance, ", "));
  out += fmt::format("ir_reading = [{}]\n", fmt::join(sn.ir_reading, ", "));
  out += fmt::format("ir_noise = {}\nir_aperture_deg = {}\nir_threshold = {}\nground_offset = {}\n", sn.ir_noise,
                     sn.ir_aperture_deg, sn.ir_threshold, sn.ground_offset);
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

// One row per searchable key: where it lives in the scenario. A number is a member of one of
// the three tables; a switch (an enum or a bool in the scenario) is read and written as 0 or 1.
struct SettingSlot {
  std::string_view key;
  double ControllerParams::*controller = nullptr;  // at most one of the three is set
  double SensorParams::*sensors = nullptr;
  double RobotParams::*robot = nullptr;
  double (*get)(const ControllerParams&) = nullptr;  // a switch: none of the three is set
  void (*set)(ControllerParams&, bool) = nullptr;
};

const std::vector<SettingSlot>& setting_slots() {
  static const std::vector<SettingSlot> slots = {
      {"theta", &ControllerParams::theta},
      {"rho", &ControllerParams::rho},
      {"decision_period", &ControllerParams::decision_period},
      {"mean_run_duration", &ControllerParams::mean_run_duration},
      {"avoid_duration", &ControllerParams::avoid_duration},
      {"back_timeout", &ControllerParams::back_timeout},
      {"c_ref", &ControllerParams::c_ref},
      {"ir_threshold", nullptr, &SensorParams::ir_threshold},
      {"ir_noise", nullptr, &SensorParams::ir_noise},
      {"ir_aperture_deg", nullptr, &SensorParams::ir_aperture_deg},
      {"cruise_speed", nullptr, nullptr, &RobotParams::cruise_speed},
      {"count_range", &ControllerParams::count_range},
      {"avoid_angle_min_deg", &ControllerParams::avoid_angle_min_deg},
      {"avoid_angle_max_deg", &ControllerParams::avoid_angle_max_deg},
      {"leave_per_second", nullptr, nullptr, nullptr,
       [](const ControllerParams& c) { return c.leave_unit == LeaveUnit::per_second ? 1.0 : 0.0; },
       [](ControllerParams& c, bool on) { c.leave_unit = on ? LeaveUnit::per_second : LeaveUnit::per_decision; }},
      {"count_walls", nullptr, nullptr, nullptr, [](const ControllerParams& c) { return c.count_walls ? 1.0 : 0.0; },
       [](ControllerParams& c, bool on) { c.count_walls = on; }},
  };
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
  return slot && slot->set;
}

bool is_step_time_key(std::string_view key) {
  return key == "decision_period" || key == "avoid_duration" || key == "back_timeout";
}

void apply_setting(Scenario& scenario, std::string_view key, double value) {
  const SettingSlot& slot = slot_of(key);
  if (slot.set) {
    if (value != 0.0 && value != 1.0)
      throw std::invalid_argument(fmt::format("{} = {}: a switch, must be 0 or 1", key, value));
    slot.set(scenario.controller, value == 1.0);
  } else if (slot.controller) {
    scenario.controller.*slot.controller = value;
  } else if (slot.sensors) {
    scenario.sensors.*slot.sensors = value;
  } else {
    scenario.robot.*slot.robot = value;
  }
}

double setting_value(const Scenario& scenario, std::string_view key) {
  const SettingSlot& slot = slot_of(key);
  if (slot.get) return slot.get(scenario.controller);
  if (slot.controller) return scenario.controller.*slot.controller;
  if (slot.sensors) return scenario.sensors.*slot.sensors;
  return scenario.robot.*slot.robot;
}

}  // namespace swarmtune::sim
