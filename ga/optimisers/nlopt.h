#pragma once
// NLopt's derivative-free algorithms behind the optimiser interface (ga/optimiser.h).
//
// Search space: the genotype box (θ, log10 ρ) ∈ [0, 1] × [0, 9] (GeneBounds), maximising the
// training fitness. One NLopt objective call = one evaluation of one candidate through the
// Ledger, which counts simulations; when the next call would exceed the budget the callback
// throws nlopt::forced_stop and the run keeps its best-so-far (the Ledger's log).
//
// Stopping: all of NLopt's tolerances (xtol, ftol, absolute and relative) are set to 0, so a
// noisy fitness cannot stop a run by looking converged; the budget is the stopping rule. An
// algorithm that still stops on its own (a simplex collapsed to roundoff, BOBYQA's trust region
// reaching its floor, a global population exhausted) is restarted from a uniform random point
// unless OptimiserOptions::restart is off.
//
// Seeding: nlopt::srand(seed) is called in the thread that runs optimize(), right before it
// (NLopt's generator is thread-local), with a seed derived from the request's seed and the
// restart index, so the stochastic algorithms (CRS2, ESCH, ISRES) repeat.
//
// Errors: an exception thrown by the objective would be replaced by NLopt's generic "nlopt
// failure"; the callback captures it, stops NLopt, and it is rethrown after optimize() returns.
// An invalid evaluation is given fitness −1 (below every valid one, which lies in [0, 1]).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ga/genotype.h"
#include "ga/optimiser.h"

namespace swarmtune::ga {

// LN_SBPLX, LN_BOBYQA, LN_COBYLA, LN_NELDERMEAD, GN_DIRECT_L, GN_CRS2_LM, GN_ESCH, GN_ISRES.
std::vector<std::string> nlopt_algorithm_names();
// Local algorithms start from a point with initial steps; global ones search the whole box.
bool is_local_algorithm(std::string_view name);

// Runs `algorithm` (and its restarts) until the ledger's budget is spent, appending to `run`.
// Local algorithms start at `start` (clipped to the box). Rounds follow options.rounds from
// `round_base`. Throws std::invalid_argument for an unknown name.
void nlopt_phase(std::string_view algorithm, const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run,
                 const Genotype& start, std::uint64_t seed, std::uint64_t round_base);

}  // namespace swarmtune::ga
