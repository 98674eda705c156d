#pragma once
// Named sets of the simulator's readings: the values docs/simulator.md gives where the paper is
// silent (what counts as a collision for D, Q's time unit, the avoidance trigger, the random walk's
// run length, c_ref), together with the controller (θ, ρ) the paper's figures are run with on them.
// A scenario file or protocol chooses one with the top-level key `readings = "NAME"`; its values
// are applied before the file's own keys, so a key the file writes still wins.
//
//   present     the readings every result committed before the calibration was made with
//               (avoidance starts counted as collisions, Q per decision, trigger at 10 cm, …);
//               equal to Scenario{}'s defaults.
//   calibrated  the readings `swarmtune fit-sim` fitted to the paper's published behaviour
//               (docs/calibration.md; results/calibration/), with θ = 1 and the fitted ρ*.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sim/scenario.h"

namespace swarmtune::sim {

struct ReadingsPreset {
  std::string_view name;
  std::string_view source;                                    // where the values come from, one line
  std::vector<std::pair<std::string_view, double>> settings;  // setting_keys() → value

  // The preset's value of `key` (e.g. "theta", "rho"); throws std::logic_error if it has none.
  double value(std::string_view key) const;
};

// The readings every command runs where it is not told otherwise: the built-in scenario and
// protocol, the shipped scenario and protocol files. A file that names no readings gets the
// scenario defaults, which are "present", so that every file written before keeps its meaning.
inline constexpr std::string_view kDefaultReadings = "calibrated";

// Every preset, "present" first.
const std::vector<ReadingsPreset>& readings_presets();
// The preset called `name`, or nullptr.
const ReadingsPreset* find_readings_preset(std::string_view name);
// The preset called `name`; throws std::invalid_argument naming `field` (the flag or key that
// gave the name), the value and the presets there are.
const ReadingsPreset& readings_preset(std::string_view name, std::string_view field = "readings");
// Sets every value of the preset `name` in `scenario`; throws as readings_preset() does.
void apply_readings(Scenario& scenario, std::string_view name, std::string_view field = "readings");
// The names, quoted and comma-separated, for messages: "present", "calibrated".
std::string readings_names();

}  // namespace swarmtune::sim
