#include "ga/run_log.h"

#include <fmt/format.h>

#include "ga/space.h"

namespace swarmtune::ga {

std::string evaluations_csv(std::span<const LogEntry> log, const GaConfig& space, Direction direction) {
  std::string text = "index,phase,round";
  for (const std::string& column : point_columns(space)) text += "," + column;
  text += ",fitness,valid,simulations,cumulative\n";
  for (std::size_t i = 0; i < log.size(); ++i) {
    const LogEntry& e = log[i];
    std::string cells;
    for (const std::string& cell : point_cells(e, space)) cells += "," + cell;
    text += fmt::format("{},{},{}{},{},{},{},{}\n", i, e.phase, e.round, cells, oriented(e.fitness, direction),
                        e.valid ? 1 : 0, e.simulations, e.cumulative);
  }
  return text;
}

nlohmann::json point_json(const fitness::Candidate& point, const GaConfig& space) {
  nlohmann::json j = nlohmann::json::object();
  if (is_paper_space(space)) j = {{"theta", point.theta}, {"rho", point.rho}};
  for (const fitness::Setting& setting : point.extra) {
    if (setting.text.empty()) j[setting.key] = setting.value;
    else j[setting.key] = setting.text;
  }
  return j;
}

}  // namespace swarmtune::ga
