#include "fitness/target_size.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "sim/rng.h"
#include "sim/world.h"

namespace swarmtune::fitness {
namespace {

sim::Scenario pair_scenario(const sim::Scenario& base, double a, double b) {
  sim::Scenario s = base;
  sim::Resource ra, rb;
  ra.radius = a;
  ra.target = true;  // the trace's target is the first of the pair; which one wins is what counts
  rb.radius = b;
  s.resources = {ra, rb};
  return s;
}

}  // namespace

void validate(const TargetSizeOptions& o, const sim::Scenario& base) {
  if (o.radii.size() < 2 || o.radii.size() > 64)
    throw std::invalid_argument(fmt::format("radii: {} given; needs 2 to 64 radii", o.radii.size()));
  std::vector<double> sorted = o.radii;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (!std::isfinite(sorted[i]) || sorted[i] <= 0.0 || sorted[i] >= base.arena_radius)
      throw std::invalid_argument(
          fmt::format("radii: {} m: each radius must be in (0, arena_radius = {}) m", sorted[i], base.arena_radius));
    if (i > 0 && sorted[i] == sorted[i - 1])
      throw std::invalid_argument(fmt::format("radii: {} m appears twice; radii must be distinct", sorted[i]));
  }
  if (o.trials < 1 || o.trials > 100000)
    throw std::invalid_argument(fmt::format("trials = {}: must be in [1, 100000]", o.trials));
  if (o.threads < 0 || o.threads > 4096)
    throw std::invalid_argument(fmt::format("threads = {}: must be in [0, 4096]", o.threads));
  validate(o.choice);
  // The two largest must fit together; every other pair then fits too.
  sim::validate(pair_scenario(base, sorted[sorted.size() - 1], sorted[sorted.size() - 2]));
}

TargetSizeResult find_target_size(const sim::Scenario& base, const TargetSizeOptions& o,
                                  const std::function<void()>& tick) {
  validate(o, base);
  TargetSizeResult r;
  r.radii = o.radii;
  std::sort(r.radii.begin(), r.radii.end());
  r.trials = o.trials;
  const std::size_t k = r.radii.size();
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < k; ++i)
    for (std::size_t j = i + 1; j < k; ++j) pairs.emplace_back(i, j);
  const std::size_t jobs = pairs.size() * static_cast<std::size_t>(o.trials);
  std::vector<int> chosen(jobs, -1);
  const auto key = [](double radius) { return static_cast<std::uint64_t>(std::llround(radius * 1e6)); };

  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, jobs, 1), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t n = range.begin(); n != range.end(); ++n) {
        const auto [i, j] = pairs[n / static_cast<std::size_t>(o.trials)];
        const auto trial = static_cast<std::uint64_t>(n % static_cast<std::size_t>(o.trials));
        // Seeds from the radii themselves and the trial, so adding a radius changes no other pair.
        const std::uint64_t seed = sim::derive_seed(o.seed, {key(r.radii[i]), key(r.radii[j]), trial});
        const sim::OccupancyTrace trace = sim::simulate(pair_scenario(base, r.radii[i], r.radii[j]), seed);
        chosen[n] = detect_choice(trace, o.choice).chosen;
        if (tick) tick();
      }
    });
  });

  r.wins.assign(k, std::vector<int>(k, 0));
  r.decided.assign(k, std::vector<int>(k, 0));
  for (std::size_t n = 0; n < jobs; ++n) {
    const auto [i, j] = pairs[n / static_cast<std::size_t>(o.trials)];
    if (chosen[n] < 0) continue;
    ++r.decided[i][j];
    ++r.decided[j][i];
    ++(chosen[n] == 0 ? r.wins[i][j] : r.wins[j][i]);
  }
  r.simulations = static_cast<long>(jobs);
  r.worst_share.assign(k, 1.0);
  r.mean_share.assign(k, 0.0);
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t j = 0; j < k; ++j) {
      if (i == j) continue;
      const double share = static_cast<double>(r.wins[i][j]) / o.trials;
      r.worst_share[i] = std::min(r.worst_share[i], share);
      r.mean_share[i] += share / static_cast<double>(k - 1);
    }
  }
  for (std::size_t i = 0; i < k; ++i) {
    if (r.preferred < 0) {
      r.preferred = static_cast<int>(i);
      continue;
    }
    const auto p = static_cast<std::size_t>(r.preferred);
    if (r.worst_share[i] > r.worst_share[p] ||
        (r.worst_share[i] == r.worst_share[p] && r.mean_share[i] > r.mean_share[p]))
      r.preferred = static_cast<int>(i);
  }
  const auto p = static_cast<std::size_t>(r.preferred);
  r.constant = true;
  for (std::size_t j = 0; j < k; ++j)
    if (j != p && !(2 * r.wins[p][j] > r.decided[p][j])) r.constant = false;
  return r;
}

}  // namespace swarmtune::fitness
