#pragma once
// The scenario's settings, each declared once: its key, the member it sets, its unit, its
// allowed values and a line of documentation with its source. The struct's own initialiser
// (sim/scenario.h) is the default; everything else is driven from these tables: the TOML reader
// and writer (parse_scenario, scenario_to_toml), the per-setting checks of validate(), the keys a
// parameter space may search (setting_keys(), apply_setting) and the reference tables of
// docs/parameters.md (settings_markdown). A check that relates two settings stays code in
// validate(), and the table names it in `bound_note` for the docs.

#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/scenario.h"

namespace swarmtune::sim {

// A simple bound on one setting's value, checked by validate() before the cross-setting checks.
// Every number is also checked finite. `checked` false: no bound beyond finiteness (or, for an
// array, the checks are code).
struct Bounds {
  bool checked = false;
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  // lo itself is refused (> lo rather than >= lo)
};
constexpr Bounds above(double lo) { return {true, lo, std::numeric_limits<double>::infinity(), true}; }
constexpr Bounds at_least(double lo) { return {true, lo, std::numeric_limits<double>::infinity(), false}; }
constexpr Bounds within(double lo, double hi) { return {true, lo, hi, false}; }

// One value of a setting that is a choice: its name in the files, and an optional gloss the
// reader's message adds in parentheses.
struct Choice {
  std::string_view name;
  std::string_view gloss;
};

// A choice setting is an enum whose values are 0, 1, ... in the order of its choices.
template <class S>
struct ChoiceAccess {
  int (*get)(const S&) = nullptr;
  void (*set)(S&, int) = nullptr;
};
template <class M>
struct MemberOf;
template <class S, class E>
struct MemberOf<E S::*> {
  using Owner = S;
  using Type = E;
};
// choice_of<&ControllerParams::density>(): the accessors of an enum member.
template <auto Member>
constexpr auto choice_of() {
  using S = typename MemberOf<decltype(Member)>::Owner;
  using E = typename MemberOf<decltype(Member)>::Type;
  return ChoiceAccess<S>{[](const S& s) { return static_cast<int>(s.*Member); },
                         [](S& s, int v) { s.*Member = static_cast<E>(v); }};
}

// One setting of the table of struct S. Exactly one of the member pointers (or `choice` with
// `choices`) is set; it says the setting's type.
template <class S>
struct Setting {
  std::string_view key;
  double S::*number = nullptr;
  int S::*integer = nullptr;
  bool S::*boolean = nullptr;
  std::string S::*text = nullptr;
  std::vector<double> S::*numbers = nullptr;
  std::optional<double> S::*optional_number = nullptr;
  ChoiceAccess<S> choice{};
  std::span<const Choice> choices{};  // a choice's values, in the enum's order
  std::string_view unit = {};
  Bounds bounds = {};
  std::string_view bound_note = {};  // a bound validate() checks as code (it involves another setting)
  bool step_time = false;            // a time the scenario counts in whole control steps
  // Searchable by a parameter space and `--set` (setting_keys()): its place in that list
  // (1, 2, ...; 0: not searchable) and, where it differs from `key`, the name it is searched by.
  // A boolean or a two-choice setting is a switch there: 0 or 1 (the choice's index).
  int search_rank = 0;
  std::string_view search_key = {};
  // scenario_to_toml writes the settings marked `written_if_any_differs` only when one of them
  // differs from the struct's default, so that files written before they existed keep their bytes.
  bool written_if_any_differs = false;
  std::string_view file_comment = {};  // written after the value in scenario_to_toml
  std::string_view doc = {};           // one line for docs/parameters.md, with its source
};

// A TOML table of the scenario: its name ("" for the top level, "resources" for each
// [[resources]] entry) and its settings in file order.
template <class S>
struct SettingTable {
  std::string_view name;
  std::string_view doc;
  std::vector<Setting<S>> settings;
};

const SettingTable<Scenario>& scenario_settings();
const SettingTable<Resource>& resource_settings();
const SettingTable<ControllerParams>& controller_settings();
const SettingTable<RobotParams>& robot_settings();
const SettingTable<SensorParams>& sensor_settings();

// The reference tables of every setting, as Markdown: what docs/parameters.md holds between
// kSettingsBegin and kSettingsEnd (`swarmtune parameters --markdown` prints it).
std::string settings_markdown();
inline constexpr std::string_view kSettingsBegin =
    "<!-- generated: scenario settings (swarmtune parameters --markdown) -->";
inline constexpr std::string_view kSettingsEnd = "<!-- end generated -->";
// `doc` with the text between its markers replaced by `block`; throws std::invalid_argument
// naming `source` if the markers are missing or out of order.
std::string with_generated_block(std::string_view doc, std::string_view block, const std::string& source);

}  // namespace swarmtune::sim
