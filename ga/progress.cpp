#include "ga/progress.h"

#include <cmath>

#include <fmt/format.h>

namespace swarmtune::ga {

void BestSoFar::offer(double f, const std::string& p, std::uint64_t g) {
  if (any && !(f > fitness)) return;
  any = true;
  fitness = f;
  point = p;
  generation = g;
}

ProgressView progress_view(const GenerationReport& r, BestSoFar& best) {
  ProgressView v;
  if (r.stats && r.generations_done > 0) best.offer(r.stats->best_fitness, r.best_point, r.generations_done - 1);
  // `best` keeps the GA's sense (higher is better) to compare; the view shows the user's values.
  v.best_so_far = oriented(best.fitness, r.direction);
  v.best_so_far_point = best.point;
  v.best_so_far_generation = best.generation;
  v.done = r.generations_done;
  v.total = r.generations_total;
  v.best_fitness = r.stats ? oriented(r.stats->best_fitness, r.direction) : 0.0;
  v.point = r.best_point;
  v.simulations = r.simulations;
  v.simulations_per_second =
      r.session_seconds > 0 ? static_cast<double>(r.session_simulations) / r.session_seconds : 0.0;
  const double per_generation =
      r.session_generations > 0 ? r.session_seconds / static_cast<double>(r.session_generations) : std::nan("");
  v.eta_seconds = per_generation * static_cast<double>(r.generations_total - r.generations_done);
  return v;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<long>(std::lround(seconds));
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s % 3600) / 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

namespace {
// The number of the generation just finished, as generations.csv counts (from 0).
std::uint64_t last_generation(const ProgressView& v) { return v.done > 0 ? v.done - 1 : 0; }
}  // namespace

std::string progress_bar(const ProgressView& v, int width) {
  const double fraction = v.total > 0 ? static_cast<double>(v.done) / static_cast<double>(v.total) : 1.0;
  const int filled = static_cast<int>(std::lround(fraction * width));
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(width - filled), '.');
  return fmt::format(
      "[{}] generation {} done ({}/{})  best so far {:.4f} ({}, generation {})  "
      "{:.0f} sim/s  ETA {}",
      bar, last_generation(v), v.done, v.total, v.best_so_far, v.best_so_far_point, v.best_so_far_generation,
      v.simulations_per_second, format_duration(v.eta_seconds));
}

std::string progress_line(const ProgressView& v) {
  return fmt::format(
      "generation {} done ({}/{}): best so far {:.4f} ({}, generation {}), "
      "this generation {:.4f}; simulations {} ({:.0f}/s), eta {}",
      last_generation(v), v.done, v.total, v.best_so_far, v.best_so_far_point, v.best_so_far_generation, v.best_fitness,
      v.simulations, v.simulations_per_second, format_duration(v.eta_seconds));
}

std::string budget_line(std::string_view command, const BudgetProgress& p) {
  const double share = p.budget > 0 ? 100.0 * static_cast<double>(p.simulations) / static_cast<double>(p.budget) : 0.0;
  const double eta =
      p.simulations > 0 && p.budget > p.simulations
          ? p.seconds * static_cast<double>(p.budget - p.simulations) / static_cast<double>(p.simulations)
          : (p.simulations >= p.budget ? 0.0 : std::nan(""));
  const std::string best = std::isnan(p.best) ? std::string("no valid evaluation yet")
                                              : fmt::format("best so far {:.4f} ({})", p.best, p.point);
  return fmt::format("{}: {} evaluations, {}/{} simulations ({:.1f} %), {}; {}, eta {}", command, p.evaluations,
                     p.simulations, p.budget, share, best, format_duration(p.seconds), format_duration(eta));
}

}  // namespace swarmtune::ga
