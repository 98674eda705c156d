#include "ga/optimisers/family.h"

namespace swarmtune::ga {

std::vector<OptimiserFamily> optimiser_families() {
  return {ga_family(), nlopt_family(), pagmo_family(), irace_family(), optuna_family(), chain_family()};
}

}  // namespace swarmtune::ga
