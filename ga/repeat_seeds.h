#pragma once
// The random streams of repeat r of an optimiser comparison. `swarmtune compare` draws them here,
// and so do the drivers outside the binary (experiments/optuna/ through the Python module), so
// that an Optuna run of repeat r trains on the same trials, starts from the same point and is
// judged on the same held-out trials as every other optimiser's repeat r: paired samples.

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "sim/rng.h"

namespace swarmtune::ga {

struct RepeatSeeds {
  std::uint64_t training = 0;   // the training evaluator's master seed
  std::uint64_t start = 0;      // the start point's stream (start_point below)
  std::uint64_t optimiser = 0;  // the optimiser's own randomness (OptimiseRequest::seed)
};

inline RepeatSeeds repeat_seeds(std::uint64_t master, int repeat) {
  const auto stream = sim::stream_id(sim::Stream::optimiser);
  const auto r = static_cast<std::uint64_t>(repeat);
  return {sim::derive_seed(master, {stream, 100, r}), sim::derive_seed(master, {stream, 101, r}),
          sim::derive_seed(master, {stream, 102, r})};
}

// The start point of repeat r: one uniform draw in [lo, hi) per box dimension, in order, from
// the start stream.
inline std::vector<double> start_point(std::uint64_t master, int repeat,
                                       std::span<const std::pair<double, double>> box) {
  sim::Rng rng(repeat_seeds(master, repeat).start);
  std::vector<double> x;
  for (const auto& [lo, hi] : box) x.push_back(rng.uniform(lo, hi));
  return x;
}

}  // namespace swarmtune::ga
