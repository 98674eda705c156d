#include "sim/readings.h"

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace swarmtune::sim {

const std::vector<ReadingsPreset>& readings_presets() {
  // Each preset names every reading it fixes, so that applying one over the other gives the one.
  static const std::vector<ReadingsPreset> presets = {
      {"present",
       "docs/simulator.md, the readings before the calibration (avoidance starts counted, Q per decision)",
       {{"theta", 1.0},
        {"rho", 600.0},
        {"leave_per_second", 0.0},
        {"ir_threshold", 24.0},
        {"count_range", 0.0},
        {"count_walls", 0.0},
        {"mean_run_duration", 5.0},
        {"avoid_duration", 1.0},
        {"back_timeout", 5.0},
        {"avoid_angle_min_deg", 90.0},
        {"avoid_angle_max_deg", 180.0},
        {"c_ref", 22.4}}},
      // The fit-sim run's generation-7 best (results/calibration/interim_confirmation.jsonl), chosen
      // among the 9 candidates the run confirmed by the targets met on two fresh sets of trials
      // (results/calibration/decision.jsonl: 7 + 7 of 10, the lowest loss of four tied at 14).
      // The unsearched readings keep their present values; c_ref is the one fit-sim measured.
      {"calibrated",
       "results/calibration/decision.jsonl (fit-sim's generation-7 best, confirmed on seeds 2 and 3)",
       {{"theta", 1.0},
        {"rho", 37.826979078282186},
        {"leave_per_second", 0.0},
        {"ir_threshold", 233.89853656234095},
        {"count_range", 0.0474197407366032},
        {"count_walls", 0.0},
        {"mean_run_duration", 6.535179981540637},
        {"avoid_duration", 1.0},
        {"back_timeout", 5.0},
        {"avoid_angle_min_deg", 90.0},
        {"avoid_angle_max_deg", 180.0},
        {"c_ref", 18.58989797625021}}},
  };
  return presets;
}

const ReadingsPreset* find_readings_preset(std::string_view name) {
  for (const ReadingsPreset& preset : readings_presets())
    if (preset.name == name) return &preset;
  return nullptr;
}

std::string readings_names() {
  std::string out;
  for (const ReadingsPreset& preset : readings_presets())
    out += fmt::format("{}\"{}\"", out.empty() ? "" : ", ", preset.name);
  return out;
}

double ReadingsPreset::value(std::string_view key) const {
  for (const auto& [k, v] : settings)
    if (k == key) return v;
  throw std::logic_error(fmt::format("readings preset \"{}\" has no {}", name, key));
}

const ReadingsPreset& readings_preset(std::string_view name, std::string_view field) {
  const ReadingsPreset* preset = find_readings_preset(name);
  if (!preset)
    throw std::invalid_argument(fmt::format("{} = \"{}\": must be one of {}", field, name, readings_names()));
  return *preset;
}

void apply_readings(Scenario& scenario, std::string_view name, std::string_view field) {
  for (const auto& [key, value] : readings_preset(name, field).settings) apply_setting(scenario, key, value);
}

}  // namespace swarmtune::sim
