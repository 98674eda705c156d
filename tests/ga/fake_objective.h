#pragma once
// Synthetic objectives for the GA tests: deterministic in (candidate, round), noisy like a
// finite number of trials, peaked at θ = 1, ρ = 600. No simulator involved.

#include <bit>
#include <cmath>
#include <span>
#include <vector>

#include "ga/objective.h"
#include "sim/rng.h"

namespace swarmtune::ga::testing {

inline double fake_quality(double theta, double rho) {
  const double dt = (theta - 1.0) / 0.35;
  const double dg = (std::log10(rho) - std::log10(600.0)) / 1.2;
  return std::exp(-dt * dt - dg * dg);
}

// `trials` simulations per evaluation; noise σ shrinking like 1/√trials. `calls`, if given,
// receives each round the objective was called with.
inline Objective fake_objective(int trials = 20, std::uint64_t stream = 1,
                                std::vector<std::uint64_t>* calls = nullptr) {
  return [trials, stream, calls](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    if (calls) calls->push_back(round);
    std::vector<fitness::Evaluation> out;
    for (const fitness::Candidate& c : candidates) {
      sim::Rng rng(sim::derive_seed(
          stream, {round, std::bit_cast<std::uint64_t>(c.theta), std::bit_cast<std::uint64_t>(c.rho)}));
      const double sigma = 0.3 / std::sqrt(static_cast<double>(trials));
      const double f = std::clamp(fake_quality(c.theta, c.rho) + sigma * rng.normal(), 0.0, 1.0);
      fitness::Evaluation e;
      e.candidate = c;
      e.overall.fitness = f;
      e.overall.n = f;
      e.overall.c = 1.0;
      e.overall.trials = trials;
      e.overall.ci_low = f - 1.96 * sigma;
      e.overall.ci_high = f + 1.96 * sigma;
      e.simulations = trials;
      out.push_back(e);
    }
    return out;
  };
}

}  // namespace swarmtune::ga::testing
