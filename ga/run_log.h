#pragma once
// An optimiser run's files as `swarmtune refine` writes them, for every writer of such a folder
// (refine, the Python module's optimize and AskTell): the log as evaluations.csv and a point as
// best.json's keys. experiments/report.py draws the folder.

#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "fitness/evaluator.h"
#include "ga/config.h"
#include "ga/objective.h"
#include "ga/optimiser.h"

namespace swarmtune::ga {

// index,phase,round, the point's columns (point_columns: the paper's theta,log10_rho,rho and any
// declared setting; a program's parameters by name, a categorical's choice as text), then
// fitness,valid,simulations,cumulative; one row per entry, in order. `direction` turns the log's
// fitness (what the optimiser ranked) back into the user's value: refine passes its space's; a
// log that holds the user's values already passes maximize.
std::string evaluations_csv(std::span<const LogEntry> log, const GaConfig& space, Direction direction);

// A point as best.json writes it: the paper's theta and rho, then every declared parameter by
// name (a categorical's choice as text).
nlohmann::json point_json(const fitness::Candidate& point, const GaConfig& space);

}  // namespace swarmtune::ga
