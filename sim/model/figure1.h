#pragma once
// Figure 1 of the paper and its deterministic counterpart. Two resources: resource 1 (index 0)
// hosts exactly the group (S_1 = N), resource 2's radius is r_1 times a ratio swept on a log
// scale. Each trial runs the Gillespie model from everyone outside to `duration`; the chosen
// resource is the one holding most individuals at the end (the caption's rule), a tie chooses
// neither. Only the ratio matters: S_2 = N ratio², μ_2 = μ ratio (perimeter law), so r_1 is a
// label.

#include <cstdint>
#include <utility>
#include <vector>

#include "sim/model/fixed_points.h"
#include "sim/model/model.h"

namespace swarmtune::sim::model {

struct Figure1Config {
  int robots = 10;            // N
  double radius1 = 0.25;      // m, resource 1 (the paper's target radius; a label here)
  double ratio_min = 0.1;     // r_2 / r_1, first point
  double ratio_max = 10.0;    // r_2 / r_1, last point
  int points = 41;            // log-spaced ratios, ends included (41 puts 1.0 in the middle)
  int trials = 1000;          // per point
  double duration = 36000.0;  // s, 10 h at the Amé et al. rates (see results/fig1/README.md)
  double theta = 0.01;        // s⁻¹
  double rho = 1667.0;
  double mu = 0.001;  // s⁻¹
  EntryLaw entry = EntryLaw::perimeter;
  std::uint64_t seed = 1;
  int threads = 0;  // 0 = all hardware threads; results do not depend on it
};

// The most SSA events one curve's bound (points × trials runs × max_events) may reach: 30 times
// the bound of the largest committed curve (results/fig1/group_size, N = 100: about 3e9), at most
// hours on one core at 6.6e6 events/s and typically a twentieth of that. validate() refuses a
// sweep past it.
inline constexpr double kMaxFigure1Events = 1e11;

// Throws std::invalid_argument naming the field, the value and what is allowed, including a
// sweep that could not finish (kMaxFigure1Events, kMaxSsaEvents).
void validate(const Figure1Config& config);

// The log-spaced ratios r_2/r_1.
std::vector<double> figure1_ratios(const Figure1Config& config);
// The two-resource model at one ratio.
Model figure1_model(const Figure1Config& config, double ratio);

struct Figure1Point {
  double ratio = 1.0;     // r_2 / r_1
  double radius2 = 0.25;  // m
  int trials = 0;
  int chose1 = 0, chose2 = 0, ties = 0;
  double share1 = 0.0;                 // chose1 / trials
  double ci_low = 0.0, ci_high = 0.0;  // 95% Wilson score interval for share1
  double mean_events = 0.0;            // SSA events per trial
};

// Trial t of point j draws from derive_seed(seed, {Stream::model, 'F1', j, t}): byte-identical
// results at any thread count.
std::vector<Figure1Point> figure1_sweep(const Figure1Config& config);

// Wilson score interval for k successes in n trials at normal quantile z (1.96 ≈ 95%).
std::pair<double, double> wilson_interval(int successes, int trials, double z = 1.959963984540054);

struct BifurcationRow {
  double ratio = 1.0;
  FixedPoint point;
};

// Every fixed point of the two-resource model at `points` log-spaced ratios over the config's
// range, with its stability.
std::vector<BifurcationRow> figure1_bifurcation(const Figure1Config& config, int points,
                                                const FixedPointOptions& options = {});

// CSV tables (header row) for results/fig1/.
std::string figure1_csv(const Figure1Config& config, const std::vector<Figure1Point>& points);
std::string bifurcation_csv(const Figure1Config& config, const std::vector<BifurcationRow>& rows);

}  // namespace swarmtune::sim::model
