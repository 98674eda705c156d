#include "sim/model/figure1.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "sim/model/ssa.h"
#include "sim/rng.h"

namespace swarmtune::sim::model {
namespace {

constexpr std::uint64_t kFigure1Tag = 0x4631;  // "F1": Figure 1's trials within Stream::model

[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& allowed) {
  throw std::invalid_argument(fmt::format("{} = {}: {}", field, value, allowed));
}

}  // namespace

void validate(const Figure1Config& c) {
  const auto positive = [](const char* field, double v) {
    if (!std::isfinite(v) || !(v > 0.0)) fail(field, fmt::format("{}", v), "must be a finite number > 0");
  };
  if (c.robots < 1) fail("robots", std::to_string(c.robots), "must be an integer >= 1");
  positive("radius1", c.radius1);
  positive("ratio_min", c.ratio_min);
  positive("ratio_max", c.ratio_max);
  if (!(c.ratio_max > c.ratio_min))
    fail("ratio_max", fmt::format("{}", c.ratio_max), fmt::format("must be > ratio_min ({})", c.ratio_min));
  if (c.points < 2 || c.points > 100000) fail("points", std::to_string(c.points), "must be in [2, 100000]");
  if (c.trials < 1 || c.trials > 100000000) fail("trials", std::to_string(c.trials), "must be in [1, 1e8]");
  positive("duration", c.duration);
  if (!std::isfinite(c.theta) || c.theta < 0.0)
    fail("theta", fmt::format("{}", c.theta), "must be a finite rate >= 0 (s^-1)");
  if (!std::isfinite(c.rho) || c.rho < 0.0) fail("rho", fmt::format("{}", c.rho), "must be a finite number >= 0");
  positive("mu", c.mu);
  if (c.threads < 0) fail("threads", std::to_string(c.threads), "must be >= 0 (0 = all hardware threads)");
  // What cannot finish is refused here, before any trial: each run within the SSA's bound, and
  // the sweep's points × trials runs within kMaxFigure1Events. Entry rates grow with resource 2's
  // radius, so the largest ratio bounds every point.
  const Model widest = figure1_model(c, c.ratio_max);
  check_ssa_work(widest, c.duration);
  const double total = max_events(widest, c.duration) * static_cast<double>(c.points) * static_cast<double>(c.trials);
  if (total > kMaxFigure1Events)
    fail("trials", std::to_string(c.trials),
         fmt::format("{} points × {} trials of up to {:.3g} events each (duration = {} s, N = {}) is up to {:.3g} "
                     "events, at most {:.0e} per curve; fewer trials, points or a shorter duration",
                     c.points, c.trials, max_events(widest, c.duration), c.duration, c.robots, total,
                     kMaxFigure1Events));
}

std::vector<double> figure1_ratios(const Figure1Config& c) {
  std::vector<double> ratios(static_cast<std::size_t>(c.points));
  const double lo = std::log10(c.ratio_min), hi = std::log10(c.ratio_max);
  for (std::size_t j = 0; j < ratios.size(); ++j)
    ratios[j] = std::pow(10.0, lo + (hi - lo) * static_cast<double>(j) / static_cast<double>(c.points - 1));
  return ratios;
}

Model figure1_model(const Figure1Config& c, double ratio) {
  ModelConfig m;
  m.robots = c.robots;
  m.radii = {c.radius1, c.radius1 * ratio};
  m.capacity_index = 0;
  m.theta = c.theta;
  m.rho = c.rho;
  m.mu = c.mu;
  m.entry = c.entry;
  return make_model(m);
}

std::pair<double, double> wilson_interval(int successes, int trials, double z) {
  if (trials <= 0) return {0.0, 1.0};
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z / (1.0 + z2 / n) * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::vector<Figure1Point> figure1_sweep(const Figure1Config& c) {
  validate(c);
  const std::vector<double> ratios = figure1_ratios(c);
  std::vector<Model> models;
  for (double r : ratios) models.push_back(figure1_model(c, r));

  // One outcome per (point, trial), written by whichever thread ran it: 0 tie, 1 or 2 chosen.
  const std::size_t trials = static_cast<std::size_t>(c.trials);
  const std::size_t total = ratios.size() * trials;
  std::vector<std::uint8_t> outcome(total, 0);
  std::vector<long> events(total, 0);
  const auto body = [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t idx = range.begin(); idx != range.end(); ++idx) {
      const std::size_t j = idx / trials, t = idx % trials;
      Rng rng(derive_seed(c.seed, {stream_id(Stream::model), kFigure1Tag, j, t}));
      SsaStats stats;
      const std::vector<int> x = simulate_ssa_final(models[j], c.duration, rng, &stats);
      outcome[idx] = x[0] > x[1] ? 1 : (x[1] > x[0] ? 2 : 0);
      events[idx] = stats.events;
    }
  };
  tbb::task_arena arena(c.threads > 0 ? c.threads : tbb::task_arena::automatic);
  arena.execute([&] { tbb::parallel_for(tbb::blocked_range<std::size_t>(0, total, 64), body); });

  std::vector<Figure1Point> points;
  for (std::size_t j = 0; j < ratios.size(); ++j) {
    Figure1Point p;
    p.ratio = ratios[j];
    p.radius2 = c.radius1 * ratios[j];
    p.trials = c.trials;
    long ev = 0;
    for (std::size_t t = 0; t < trials; ++t) {
      const std::uint8_t o = outcome[j * trials + t];
      (o == 1 ? p.chose1 : (o == 2 ? p.chose2 : p.ties)) += 1;
      ev += events[j * trials + t];
    }
    p.share1 = static_cast<double>(p.chose1) / static_cast<double>(p.trials);
    std::tie(p.ci_low, p.ci_high) = wilson_interval(p.chose1, p.trials);
    p.mean_events = static_cast<double>(ev) / static_cast<double>(p.trials);
    points.push_back(p);
  }
  return points;
}

std::vector<BifurcationRow> figure1_bifurcation(const Figure1Config& config, int points,
                                                const FixedPointOptions& options) {
  Figure1Config c = config;
  c.points = points;
  validate(c);
  std::vector<BifurcationRow> rows;
  for (double r : figure1_ratios(c))
    for (FixedPoint& p : find_fixed_points(figure1_model(c, r), options)) rows.push_back({r, std::move(p)});
  return rows;
}

std::string figure1_csv(const Figure1Config& c, const std::vector<Figure1Point>& points) {
  std::string out =
      "robots,duration_s,ratio,radius1_m,radius2_m,trials,chose_resource1,chose_resource2,ties,share_resource1,ci_low,"
      "ci_high,mean_events\n";
  for (const Figure1Point& p : points)
    out += fmt::format("{},{:g},{:.6g},{:g},{:.6g},{},{},{},{},{:.4f},{:.4f},{:.4f},{:.1f}\n", c.robots, c.duration,
                       p.ratio, c.radius1, p.radius2, p.trials, p.chose1, p.chose2, p.ties, p.share1, p.ci_low,
                       p.ci_high, p.mean_events);
  return out;
}

std::string bifurcation_csv(const Figure1Config& c, const std::vector<BifurcationRow>& rows) {
  std::string out = "robots,ratio,radius2_m,x1,x2,outside,stability,lead_eigenvalue,favoured_resource\n";
  for (const BifurcationRow& r : rows)
    out += fmt::format("{},{:.6g},{:.6g},{:.6f},{:.6f},{:.6f},{},{:.6g},{}\n", c.robots, r.ratio, c.radius1 * r.ratio,
                       r.point.x[0], r.point.x[1], r.point.outside, to_string(r.point.stability),
                       r.point.eigenvalues.front().real(), r.point.favoured() + 1);
  return out;
}

}  // namespace swarmtune::sim::model
