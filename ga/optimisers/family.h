#pragma once
// The optimisers, one family per file in ga/optimisers/: the GA (ga.cpp), NLopt
// (nlopt.cpp), pagmo2 (pagmo.cpp), irace (irace.cpp), Optuna (optuna.cpp) and "ga+NAME" chains (chain.cpp). A family names the
// optimisers it makes and makes them; make_optimiser() and optimiser_names() (ga/optimiser.h)
// ask every family in optimiser_families() (families.cpp). Adding a tuner is adding a file
// here with its family, and one line to families.cpp and ga/CMakeLists.txt.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ga/optimiser.h"

namespace swarmtune::ga {

struct OptimiserFamily {
  std::string_view label;                                                     // "NLopt", for messages
  std::vector<std::string> (*names)();                                        // what make() accepts
  Optimiser (*make)(std::string_view name, const OptimiserOptions& options);  // name ∈ names()
};

OptimiserFamily ga_family();
OptimiserFamily nlopt_family();
OptimiserFamily pagmo_family();
OptimiserFamily irace_family();
OptimiserFamily optuna_family();
OptimiserFamily chain_family();

// The centre of the box, every gene at the middle of its range: where a local algorithm starts
// when the request names no start.
inline Genotype box_centre(const GaConfig& config) {
  Genotype g;
  for (const Parameter& p : parameters(config)) g.genes.push_back(0.5 * (p.gene_lo() + p.gene_hi()));
  return g;
}

// Every family, in the order optimiser_names() lists their names.
std::vector<OptimiserFamily> optimiser_families();

// An optimiser whose run is `phase(ledger, run, request)` on a fresh Ledger: the one place a
// run's budget is set up, for every family.
template <typename Phase>
Optimiser ledgered(std::string name, const GaConfig& space, Phase phase) {
  return {std::move(name), [phase, space](const Objective& objective, const OptimiseRequest& request) {
            OptimiserRun run;
            Ledger ledger(objective, request, run, space);
            phase(ledger, run, request);
            return run;
          }};
}

}  // namespace swarmtune::ga
