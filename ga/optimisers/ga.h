#pragma once
// The paper's generational GA (ga/generational.h) as an optimiser: "ga".

#include <cstdint>

#include "ga/optimiser.h"

namespace swarmtune::ga {

// The GA until the ledger's limit. The GA needs a whole evaluated generation to breed the next,
// so the last generation that does not fit is TRUNCATED: its first affordable distinct
// genotypes (population order: the elites first, then children) are evaluated and logged, and
// the run ends there — the budget is used to the last evaluation that fits. Generation g uses
// round round_base + g. Returns the rounds used (generations begun).
std::uint64_t ga_phase(const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run, std::uint64_t seed,
                       std::uint64_t round_base);

}  // namespace swarmtune::ga
