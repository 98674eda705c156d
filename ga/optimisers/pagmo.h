#pragma once
// pagmo2's evolution strategies behind the optimiser interface (ga/optimiser.h): CMA-ES
// ("cmaes") and exponential natural evolution strategies ("xnes"), Debian's libpagmo-dev 2.18.
//
// Search space: pagmo sees the unit box [0, 1]² and the adapter maps it onto the genotype box
// (θ, log10 ρ) gene by gene, so both algorithms' step sizes are fractions of each gene's range
// whatever the bounds (θ spans 1, log10 ρ spans 9 decades). pagmo minimises: it is given
// −fitness, and an invalid evaluation is given +1 (fitness −1, below every valid one).
//
// One generation per evolve() call (gen = 1, memory = true keeps the adapted distribution
// between calls), so the adapter knows the generation and can pick the round: one round for
// every evaluation under RoundPolicy::fixed (common random numbers), round_base + generation
// under RoundPolicy::fresh (new trials each generation, the GA's policy; the initial population
// is generation 0). Every evaluation goes through the Ledger one candidate at a time; when the
// next would exceed the budget the Ledger refuses, the generation in progress is cut there, and
// the run keeps its log — the budget is used to the last evaluation that fits.
//
// Stopping: pagmo 2.18's cmaes and xnes stop on their own once the population's spread in x or
// in f falls below xtol / ftol. Under common random numbers the fitness of a finite trial set is
// piecewise constant, and on such a plateau cmaes with the defaults (1e-6) stops within a few
// generations (measured: after 24 evaluations at λ = 6). Both are set to 0, so only the budget stops a run. A run that still
// stops (no evaluation in a generation) is restarted from a fresh population unless
// OptimiserOptions::restart is off.
//
// Seeding: the initial population is drawn from our own stream (sim::Rng, derived from the
// request's seed and the restart index), not from pagmo's generator; pagmo's own seed (32 bits)
// is derived from the same seed. pagmo samples through std::normal_distribution, so the same
// seed repeats the same log with the same standard library, not across standard libraries.
//
// Not offered: pagmo's sade, de and pso refuse a stochastic problem ("The problem appears to be
// stochastic ... cannot deal with it", pagmo 2.18), and a problem that hid its noise would have
// them keep each parent's lucky score for ever (they never re-evaluate a parent).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ga/genotype.h"
#include "ga/optimiser.h"

namespace swarmtune::ga {

// "cmaes", "xnes".
std::vector<std::string> pagmo_algorithm_names();
bool is_pagmo_algorithm(std::string_view name);

// Runs `algorithm` (and its restarts) until the ledger's budget is spent, appending to `run`.
// With `start`, the first population's first individual is `start` (clipped to the box); the
// others are uniform in the box. Throws std::invalid_argument for an unknown name.
void pagmo_phase(std::string_view algorithm, const OptimiserOptions& options, Ledger& ledger, OptimiserRun& run,
                 const std::optional<Genotype>& start, std::uint64_t seed, std::uint64_t round_base);

}  // namespace swarmtune::ga
