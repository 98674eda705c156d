#pragma once
// Flags that refine and compare share: how the optimisers behind ga/optimiser.h are set up.

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "fitness/protocol.h"
#include "ga/optimiser.h"

namespace swarmtune::cli {

struct OptimiserFlags {
  int ga_population = 16;  // small: a budget of hundreds of evaluations, not 64 000
  double ga_fraction = 0.5;
  double step_theta = 0.2;
  double step_log_rho = 2.0;
  double xtol_theta = 1e-3;
  double xtol_log_rho = 1e-2;
  int es_population = 0;  // pagmo's cmaes/xnes: 0 = 4 + 3 ln n (6 for two genes)
  double es_sigma0 = 0.3;
  std::string noise = "crn";
  bool no_restart = false;
  std::string rscript = "Rscript";          // irace: the R interpreter
  std::string python = "/usr/bin/python3";  // optuna-*: the Python with Optuna
};

void add_optimiser_flags(CLI::App& command, OptimiserFlags& flags);
// What of the flags shapes a run's search (not where the interpreters are), for a resume's check.
nlohmann::json optimiser_settings(const OptimiserFlags& flags);
// The options, with deduplication following the protocol's common random numbers; validated.
// `space` gives the parameter space (ga/space.h: θ's and ρ's ranges and σ, the further
// parameters), e.g. resolve_space()'s; by default the paper's (θ, log10 ρ).
ga::OptimiserOptions optimiser_options(const OptimiserFlags& flags, const fitness::Protocol& protocol,
                                       const ga::GaConfig& space = {});

}  // namespace swarmtune::cli
