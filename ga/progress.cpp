#include "ga/progress.h"

#include <cmath>

#include <fmt/format.h>

namespace swarmtune::ga {

ProgressView progress_view(const GenerationReport& r) {
  ProgressView v;
  v.done = r.generations_done;
  v.total = r.generations_total;
  v.best_fitness = r.stats ? r.stats->best_fitness : 0.0;
  v.theta = r.best.theta;
  v.rho = r.best.rho;
  v.simulations = r.simulations;
  v.simulations_per_second =
      r.session_seconds > 0 ? static_cast<double>(r.session_simulations) / r.session_seconds : 0.0;
  const double per_generation =
      r.session_generations > 0 ? r.session_seconds / static_cast<double>(r.session_generations)
                                : std::nan("");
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

std::string progress_bar(const ProgressView& v, int width) {
  const double fraction = v.total > 0 ? static_cast<double>(v.done) / static_cast<double>(v.total) : 1.0;
  const int filled = static_cast<int>(std::lround(fraction * width));
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(width - filled), '.');
  return fmt::format("[{}] gen {}/{}  best {:.4f} (θ {:.3f}, ρ {:.4g})  {:.0f} sim/s  ETA {}", bar,
                     v.done, v.total, v.best_fitness, v.theta, v.rho, v.simulations_per_second,
                     format_duration(v.eta_seconds));
}

std::string progress_line(const ProgressView& v) {
  return fmt::format("generation {}/{} best {:.4f} theta {:.4f} rho {:.5g} simulations {} "
                     "({:.0f}/s) eta {}",
                     v.done, v.total, v.best_fitness, v.theta, v.rho, v.simulations,
                     v.simulations_per_second, format_duration(v.eta_seconds));
}

}  // namespace swarmtune::ga
