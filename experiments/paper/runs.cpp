// swarmtune experiment NAME [--quick] [--out DIR] [--threads J] [--seed S] [--theta T --rho R]
//                           [--params-from best.json] [--config FILE]
// The paper's Results, one NAME per figure (experiments/runs/NAME.toml holds its settings).

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include "experiments/paper/runs.h"
#include "sim/io.h"
#include "sim/rng.h"
#include "sim/checksum.h"
#include "sim/readings.h"
#include "sim/scenario.h"
#include "sim/trace.h"
#include "sim/world.h"

namespace swarmtune::paper {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

Json to_json(const toml::node& node, const std::string& where) {
  if (const auto* t = node.as_table()) {
    Json out = Json::object();
    for (const auto& [k, v] : *t) out[std::string(k.str())] = to_json(v, where + "." + std::string(k.str()));
    return out;
  }
  if (const auto* a = node.as_array()) {
    Json out = Json::array();
    for (std::size_t i = 0; i < a->size(); ++i) out.push_back(to_json(*a->get(i), where));
    return out;
  }
  if (const auto* v = node.as_integer()) return v->get();
  if (const auto* v = node.as_floating_point()) return v->get();
  if (const auto* v = node.as_string()) return v->get();
  if (const auto* v = node.as_boolean()) return v->get();
  throw std::invalid_argument(fmt::format("{}: unsupported TOML value type", where));
}

}  // namespace

Settings::Settings(const fs::path& path, bool quick) : file_(path) {
  toml::table table;
  std::string text;
  try {
    text = sim::read_file(path.string(), sim::kMaxSettingsBytes);
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());
  }
  try {
    table = toml::parse(text, path.string());
  } catch (const toml::parse_error& e) {
    throw std::invalid_argument(fmt::format("{}: {}", path.string(), sim::one_line(e.description())));
  }
  values_ = to_json(table, path.string());
  if (quick) {
    if (!values_.contains("quick") || !values_["quick"].is_object())
      throw std::invalid_argument(fmt::format("{}: --quick needs a [quick] table", path.string()));
    for (const auto& [k, v] : values_["quick"].items()) values_[k] = v;
  }
  values_.erase("quick");
}

bool Settings::has(const std::string& key) const { return values_.contains(key); }

const Json& Settings::at(const std::string& key) const {
  if (!values_.contains(key)) throw std::invalid_argument(fmt::format("{}: missing key '{}'", file_.string(), key));
  return values_.at(key);
}

double Settings::number(const std::string& key) const {
  const Json& v = at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw std::invalid_argument(fmt::format("{}: {} = {}: must be a finite number", file_.string(), key, v.dump()));
  return v.get<double>();
}
double Settings::number(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }

int Settings::integer(const std::string& key) const {
  const Json& v = at(key);
  if (!v.is_number_integer() || v.get<long long>() < -1'000'000'000 || v.get<long long>() > 1'000'000'000)
    throw std::invalid_argument(fmt::format("{}: {} = {}: must be an integer", file_.string(), key, v.dump()));
  return v.get<int>();
}
int Settings::integer(const std::string& key, int fallback) const { return has(key) ? integer(key) : fallback; }

std::string Settings::text(const std::string& key) const {
  const Json& v = at(key);
  if (!v.is_string())
    throw std::invalid_argument(fmt::format("{}: {} = {}: must be a string", file_.string(), key, v.dump()));
  return v.get<std::string>();
}

std::vector<double> Settings::numbers(const std::string& key) const {
  const Json& v = at(key);
  std::vector<double> out;
  if (v.is_array())
    for (const Json& item : v)
      if (item.is_number() && std::isfinite(item.get<double>())) out.push_back(item.get<double>());
  if (!v.is_array() || out.size() != v.size() || out.empty())
    throw std::invalid_argument(
        fmt::format("{}: {} = {}: must be a non-empty array of numbers", file_.string(), key, v.dump()));
  return out;
}

std::vector<int> Settings::integers(const std::string& key) const {
  const Json& v = at(key);
  std::vector<int> out;
  if (v.is_array())
    for (const Json& item : v)
      if (item.is_number_integer()) out.push_back(item.get<int>());
  if (!v.is_array() || out.size() != v.size() || out.empty())
    throw std::invalid_argument(
        fmt::format("{}: {} = {}: must be a non-empty array of integers", file_.string(), key, v.dump()));
  return out;
}

fs::path Settings::path(const std::string& key) const {
  fs::path p = text(key);
  return p.is_absolute() ? p : file_.parent_path() / p;
}

const std::vector<Table1Row>& table1() {
  static const std::vector<Table1Row> rows = {
      {10, 0.250, 1.000, 3600.0}, {20, 0.334, 1.335, 4804.6}, {30, 0.385, 1.541, 5546.3}, {40, 0.440, 1.761, 6340.0},
      {50, 0.476, 1.905, 6858.6}, {60, 0.502, 2.010, 7235.3}, {70, 0.519, 2.078, 7479.3}, {80, 0.544, 2.177, 7837.6},
      {90, 0.570, 2.279, 8204.5}, {100, 0.578, 2.312, 8323.1}};
  return rows;
}

const Table1Row& table1_row(int robots) {
  for (const Table1Row& row : table1())
    if (row.robots == robots) return row;
  throw std::invalid_argument(fmt::format("group size {}: not in Table 1 (10, 20, ..., 100)", robots));
}

sim::Scenario with_params(sim::Scenario scenario, const ParamSet& set) {
  if (!set.readings.empty()) sim::apply_readings(scenario, set.readings);
  scenario.controller.theta = set.theta;
  scenario.controller.rho = set.rho;
  if (!set.radius_scale.empty()) {
    const auto it = set.radius_scale.find(scenario.robots);
    if (it == set.radius_scale.end())
      throw std::invalid_argument(
          fmt::format("--targets derived: {} has no derived target for {} robots; run "
                      "swarmtune experiment target-size for that group size",
                      set.radius_scale_source, scenario.robots));
    // The setup scales with its target the way Table 1 scales it: every resource and the arena
    // by the same factor (area ratios and target/arena stay), the duration with the arena (s/m
    // stays), on the control-step grid.
    const double f = it->second;
    for (sim::Resource& r : scenario.resources) {
      r.radius *= f;
      if (r.x) *r.x *= f, *r.y *= f;
    }
    scenario.arena_radius *= f;
    scenario.duration = std::round(scenario.duration * f / scenario.control_step) * scenario.control_step;
    sim::validate(scenario);
  }
  return scenario;
}

std::map<int, double> derived_radius_scale(const std::string& path) {
  const nlohmann::json j = nlohmann::json::parse(sim::read_file(path, sim::kMaxSettingsBytes), nullptr, false);
  std::map<int, double> scale;
  const auto bad = [&](const std::string& what) {
    return std::invalid_argument(
        fmt::format("--targets-from {}: {} (expected the summary.json of swarmtune experiment "
                    "target-size)",
                    path, what));
  };
  if (j.is_discarded() || !j.is_object()) throw bad("not a JSON object");
  if (!j.contains("results") || !j["results"].is_object() || !j["results"].contains("paper") ||
      !j["results"]["paper"].is_array())
    throw bad("no results.paper array");
  for (const auto& row : j["results"]["paper"]) {
    if (!row.is_object() || !row.contains("robots") || !row["robots"].is_number_integer() ||
        !row.contains("derived_over_paper") || !row["derived_over_paper"].is_number())
      throw bad("a results.paper entry lacks robots or derived_over_paper");
    const double f = row["derived_over_paper"].get<double>();
    if (!std::isfinite(f) || f <= 0.0 || f > 100.0)
      throw bad(fmt::format("derived_over_paper = {}: must be in (0, 100]", f));
    scale[row["robots"].get<int>()] = f;
  }
  if (scale.empty()) throw bad("results.paper is empty");
  return scale;
}

sim::Scenario table1_scenario(const Context& context, int robots, const ParamSet& set) {
  table1_row(robots);
  const std::string pattern = context.settings.text("scenario_pattern");
  const fs::path p = context.settings.file().parent_path() / fmt::format(fmt::runtime(pattern), robots);
  return with_params(sim::load_scenario(p.string()), set);
}

namespace {
constexpr std::uint64_t kExperimentStream = 0x45585054;  // "EXPT"
}  // namespace

std::uint64_t trial_seed(const Context& context, std::initializer_list<std::uint64_t> keys) {
  std::uint64_t h = sim::derive_seed(context.seed, {kExperimentStream, sim::fnv1a64(context.name)});
  for (std::uint64_t k : keys) h = sim::derive_seed(h, {k});
  return h;
}

std::uint64_t ratio_key(double ratio) { return static_cast<std::uint64_t>(std::llround(ratio * 1e6)); }

Progress::Progress(std::string name, std::string what, std::size_t total)
    : name_(std::move(name)),
      what_(std::move(what)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void Progress::tick() {
  const std::size_t done = ++done_;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || now - last_ < std::chrono::seconds(5)) return;
  last_ = now;
  print(done);
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  print(done_.load());
}

void Progress::finish_all(const std::string& note) {
  std::lock_guard lock(mutex_);
  done_ = total_;
  print(total_, note);
}

void Progress::print(std::size_t done, const std::string& where) {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  fmt::print(stderr, "{}: {}: {}/{} runs{}, {:.1f} s\n", name_, what_, done, total_, where, seconds);
}

std::string cell(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return fmt::format("{}", value);
}

double parse_cell(const std::string& text) {
  if (text == "nan") return std::nan("");
  if (text == "inf") return INFINITY;
  if (text == "-inf") return -INFINITY;
  return std::stod(text);
}

Json json_number(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

void write_text(const fs::path& path, const std::string& text) { sim::write_file_atomic(path.string(), text); }
void write_json(const fs::path& path, const Json& value) { write_text(path, value.dump(2) + "\n"); }

namespace {
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}
std::string join_csv(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
  return out;
}
}  // namespace

namespace {
fs::path provenance_path(const fs::path& table) { return fs::path(table.string() + ".settings.json"); }

// "trials: 100 in the file, 6 now; ..." over the keys that differ. Lists (ratios, group sizes)
// only say which points a run has, and rows are keyed by point, so they may differ; scalars
// (trials, durations, levels) say how every point was made, and may not.
std::string differences(const Json& stored, const Json& now) {
  std::string out;
  const auto note = [&out](const std::string& key, const Json* a, const Json* b) {
    out += fmt::format("{}{}: {} in the file, {} now", out.empty() ? "" : "; ", key, a ? a->dump() : "absent",
                       b ? b->dump() : "absent");
  };
  std::vector<std::string> keys;
  for (const auto& [k, v] : stored.items()) keys.push_back(k);
  for (const auto& [k, v] : now.items())
    if (!stored.contains(k)) keys.push_back(k);
  for (const std::string& k : keys) {
    const Json* a = stored.contains(k) ? &stored.at(k) : nullptr;
    const Json* b = now.contains(k) ? &now.at(k) : nullptr;
    if (a && b && *a == *b) continue;
    if (a && b && a->is_array() && b->is_array()) continue;  // which points: a sweep may grow
    if (a && b && a->is_object() && b->is_object()) {
      std::string inner = differences(*a, *b);
      out += (out.empty() ? "" : "; ") + inner;
      continue;
    }
    note(k, a, b);
  }
  return out;
}
}  // namespace

Json provenance(const Context& context) {
  Json out = {{"settings", context.settings.as_json()}, {"seed", context.seed}, {"simulator", simulator_fingerprint()}};
  // Tables say which set of readings made them (all but fig1's: the model has none).
  if (!context.sets.empty() && !context.sets.front().readings.empty()) out["readings"] = context.sets.front().readings;
  return out;
}

std::string simulator_fingerprint() {
  static const std::string fingerprint = [] {
    sim::Scenario scenario = sim::figure4a_scenario();
    scenario.duration = 300.0;
    const std::string csv = sim::trace_to_csv(sim::simulate(scenario, 1, {}));
    return fmt::format("{:016x}", sim::fnv1a64(csv));
  }();
  return fingerprint;
}

namespace {

// A cell as cell() writes it: a whole decimal, "nan", "inf" or "-inf"; nothing before or after.
bool read_number(std::string_view text, double& value) {
  if (text == "nan") return value = std::nan(""), true;
  if (text == "inf") return value = INFINITY, true;
  if (text == "-inf") return value = -INFINITY, true;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return !text.empty() && ec == std::errc{} && end == text.data() + text.size();
}

bool read_count(std::string_view text, unsigned long long& value) {
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return !text.empty() && ec == std::errc{} && end == text.data() + text.size();
}

// Columns whose cells are counts of trials or robots, the seed, a 0/1 flag, or a share or a
// p-value in [0, 1]; every other cell but the set's label is one number or a ';' list of them
// (times_s), in cell() form.
bool is_count_column(const std::string& name) {
  return name == "trials" || name == "target" || name == "other" || name == "ties" || name == "reached" ||
         name == "censored" || name == "robots" || name == "seed";
}

// Why a stored row cannot be reused ("" when it can): its field count, a cell that is not what
// its column holds, or counts that do not add up to its trials.
std::string row_problem(const std::vector<std::string>& columns, const std::vector<std::string>& row) {
  if (row.size() != columns.size()) return fmt::format("{} fields for {} columns", row.size(), columns.size());
  std::map<std::string, unsigned long long> counts;
  std::size_t listed = 0;
  bool has_list = false;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const std::string& name = columns[i];
    const std::string& text = row[i];
    const auto bad = [&](const std::string& allowed) {
      return fmt::format("column {} ({}) = '{}': {}", i + 1, name, text, allowed);
    };
    if (name == "set") {
      if (text.empty() || text.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos)
        return bad("must be a parameter set's label");
      continue;
    }
    if (is_count_column(name)) {
      unsigned long long n = 0;
      if (!read_count(text, n) || (name != "seed" && n > 1'000'000'000ULL)) return bad("must be a whole number >= 0");
      counts[name] = n;
      continue;
    }
    if (name == "discriminates") {
      if (text != "0" && text != "1") return bad("must be 0 or 1");
      continue;
    }
    std::size_t items = 0;
    for (std::size_t start = 0;;) {
      const std::size_t end = text.find(';', start);
      double value = 0.0;
      if (!read_number(std::string_view(text).substr(start, end == std::string::npos ? std::string::npos : end - start),
                       value))
        return bad("must be a number (or a ';' list of numbers)");
      if ((name == "share" || name == "p_value") && !(value >= 0.0 && value <= 1.0)) return bad("must be in [0, 1]");
      ++items;
      if (end == std::string::npos) break;
      start = end + 1;
    }
    if (items > 1 || name == "times_s") has_list = true, listed = items;
  }
  if (counts.contains("trials")) {
    const unsigned long long trials = counts["trials"];
    if (counts.contains("target") && counts.contains("other") && counts.contains("ties") &&
        counts["target"] + counts["other"] + counts["ties"] != trials)
      return fmt::format("target + other + ties = {} + {} + {}: must add up to trials = {}", counts["target"],
                         counts["other"], counts["ties"], trials);
    if (counts.contains("reached") && counts.contains("censored") && counts["reached"] + counts["censored"] != trials)
      return fmt::format("reached + censored = {} + {}: must add up to trials = {}", counts["reached"],
                         counts["censored"], trials);
    if (has_list && listed != trials) return fmt::format("{} times listed: must be one per trial ({})", listed, trials);
  }
  return {};
}

// The first of PATH.damaged, PATH.damaged.2, ... that does not exist yet: an earlier copy is
// never overwritten.
fs::path damaged_path(const fs::path& table) {
  fs::path out(table.string() + ".damaged");
  for (int k = 2; fs::exists(out); ++k) out = fs::path(table.string() + ".damaged." + std::to_string(k));
  return out;
}

}  // namespace

PointTable::PointTable(fs::path path, std::vector<std::string> columns, std::size_t key_columns, Json made_by)
    : path_(std::move(path)), provenance_(std::move(made_by)), columns_(std::move(columns)), key_columns_(key_columns) {
  std::error_code missing;
  if (!fs::exists(path_, missing)) return;
  const std::string text = sim::read_file(path_.string());  // a regular file, capped
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) return;
  std::string next;
  if (std::getline(in, next) && !next.empty()) {  // rows to resume: made the same way?
    const fs::path record = provenance_path(path_);
    const Json stored = fs::exists(record)
                            ? Json::parse(sim::read_file(record.string(), sim::kMaxSettingsBytes), nullptr, false)
                            : Json();
    const std::string why = stored.is_discarded() || stored.is_null()
                                ? std::string("no readable ") + record.filename().string()
                                : differences(stored, provenance_);
    if (!why.empty())
      throw std::invalid_argument(fmt::format(
          "{}: its rows were made with other settings ({}); refusing to mix them with this run's. Use another --out "
          "(the default is out/NAME) or delete the file to start afresh",
          path_.string(), why));
  }
  // What cannot be trusted is kept aside, whole, before the first add() rewrites the table.
  const auto keep_aside = [&](const std::string& why, const std::string& then) {
    const fs::path copy = damaged_path(path_);
    sim::write_file_atomic(copy.string(), text);
    fmt::print(stderr, "{}: {}; the file is kept as {}; {}\n", path_.string(), why, copy.string(), then);
  };
  PointRows read = parse_point_rows(text, columns_);
  if (!read.header_matches) {
    keep_aside("its header is not this version's columns", "starting afresh");
    return;
  }
  rows_ = std::move(read.rows);
  if (read.bad > 0)
    keep_aside(fmt::format("{} of its rows cannot be trusted (first at {})", read.bad, read.first_bad),
               fmt::format("those points are run again, the {} others reused", rows_.size()));
}

const std::vector<std::string>* PointTable::find(const std::vector<std::string>& key) const {
  for (const auto& row : rows_)
    if (std::equal(key.begin(), key.end(), row.begin(), row.begin() + static_cast<std::ptrdiff_t>(key_columns_))) {
      ++reused_;
      return &row;
    }
  return nullptr;
}

void PointTable::add(std::vector<std::string> row) {
  if (row.size() != columns_.size())
    throw std::logic_error(
        fmt::format("{}: row of {} fields for {} columns", path_.string(), row.size(), columns_.size()));
  bool replaced = false;
  for (auto& existing : rows_)
    if (std::equal(row.begin(), row.begin() + static_cast<std::ptrdiff_t>(key_columns_), existing.begin())) {
      existing = row;
      replaced = true;
    }
  if (!replaced) rows_.push_back(std::move(row));
  save();
}

std::size_t PointTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  throw std::logic_error(fmt::format("{}: no column {}", path_.string(), name));
}

void PointTable::save() const {
  write_json(provenance_path(path_), provenance_);  // first: a table never has rows without its record
  write_text(path_, point_table_text(columns_, rows_));
}

const std::vector<std::string>& choice_columns() {
  // The first 9 are a point's identity: a row is reused on restart only if all match.
  static const std::vector<std::string> columns = {
      "set",           "theta",        "rho",    "robots", "ratio", "trials", "seed",    "duration",
      "target_radius", "other_radius", "target", "other",  "ties",  "share",  "p_value", "discriminates"};
  return columns;
}

const std::vector<std::string>& time_columns() {
  // The first 8 are a point's identity.
  static const std::vector<std::string> columns = {"set",      "theta",    "rho",          "robots",         "trials",
                                                   "seed",     "cap_s",    "appears_at_s", "reached",        "censored",
                                                   "median_s", "ci_low_s", "ci_high_s",    "mean_reached_s", "times_s"};
  return columns;
}

PointRows parse_point_rows(std::string_view text, const std::vector<std::string>& columns) {
  PointRows out;
  std::istringstream in{std::string(text)};
  std::string line;
  if (!std::getline(in, line) || line != join_csv(columns)) return out;
  out.header_matches = true;
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    std::vector<std::string> row = split_csv(line);
    const std::string why = row_problem(columns, row);
    if (why.empty()) {
      out.rows.push_back(std::move(row));
    } else if (out.bad++ == 0) {
      out.first_bad = fmt::format("line {}: {}", number, why);
    }
  }
  return out;
}

std::string point_table_text(const std::vector<std::string>& columns,
                             const std::vector<std::vector<std::string>>& rows) {
  std::string text = join_csv(columns) + "\n";
  for (const auto& row : rows) text += join_csv(row) + "\n";
  return text;
}

const std::vector<Experiment>& experiments() {
  static const std::vector<Experiment> table = {
      {"fig4ab", "Figures 4A and 4B: robots on each resource over time", run_fig4ab},
      {"fig4c", "Figure 4C: the share that chooses the target against the size ratio", run_fig4c},
      {"fig4d", "Figure 4D: decision time against group size", run_fig4d},
      {"fig5ab", "Figures 5A and 5B: adaptation when the target appears at 300 s", run_fig5ab},
      {"fig5c", "Figure 5C: adaptation time against group size", run_fig5c},
      {"table1", "Table 1: every group size on its own set-up", run_table1},
      {"fig1", "Figure 1: the model's stable states", run_fig1},
      {"target-size", "the target radius this simulator's robots prefer", run_target_size}};
  return table;
}

const Experiment* find_experiment(const std::string& name) {
  for (const Experiment& e : experiments())
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace swarmtune::paper
