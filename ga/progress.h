#pragma once
// Progress text for a GA run: a one-line bar redrawn in place on a terminal, plain lines
// otherwise (logs, pipes, CI). Pure formatting; the caller decides where it goes.

#include <cmath>
#include <string>
#include <string_view>

#include "ga/run.h"

namespace swarmtune::ga {

// Generations are numbered from 0, as in generations.csv and the plots: after generation g,
// done = g + 1 of total.
struct ProgressView {
  std::uint64_t done = 0, total = 0;  // generations finished, of total
  double best_fitness = 0.0;          // latest generation's best (training)
  std::string point;                  // its parameters (GenerationReport::best_point)
  double best_so_far = 0.0;           // the best training fitness of any generation yet
  std::string best_so_far_point;
  std::uint64_t best_so_far_generation = 0;
  double simulations_per_second = 0.0;  // this session
  double eta_seconds = 0.0;             // remaining generations at this session's pace
  long simulations = 0;
};

// The best training fitness seen so far in a run, carried from one report to the next (a
// generation's best is a noisy estimate, so the latest one may be lower than an earlier one). In
// the GA's sense (higher is better: a minimised value negated, ga/objective.h).
struct BestSoFar {
  bool any = false;
  double fitness = 0.0;
  std::string point;
  std::uint64_t generation = 0;
  void offer(double fitness, const std::string& point, std::uint64_t generation);
};

// Updates `best` with the report's generation, then fills the view from both.
ProgressView progress_view(const GenerationReport& report, BestSoFar& best);

// "1h02m", "3m07s", "12s"; "?" for a non-finite or negative time.
std::string format_duration(double seconds);
// Without a leading '\r' or trailing newline; `width` is the bar's cells.
std::string progress_bar(const ProgressView& view, int width = 30);
std::string progress_line(const ProgressView& view);

// Progress of an optimiser spending a budget of simulations (refine): evaluations so far, the
// share of the budget spent, the best training fitness yet and where, and an ETA at the pace so
// far. "refine: 12 evaluations, 48/30000 simulations (0.2 %), best so far 0.4100 (theta 0.6100,
// rho 1.2e+05); 3s, eta 31m10s". A best of NaN (nothing valid yet) reads "no valid evaluation yet".
struct BudgetProgress {
  long evaluations = 0, simulations = 0, budget = 0;
  double best = std::nan("");
  std::string point;     // where the best is (ga/space.h's point_text)
  double seconds = 0.0;  // wall time so far
};
std::string budget_line(std::string_view command, const BudgetProgress& p);

}  // namespace swarmtune::ga
