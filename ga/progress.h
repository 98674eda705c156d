#pragma once
// Progress text for a GA run: a one-line bar redrawn in place on a terminal, plain lines
// otherwise (logs, pipes, CI). Pure formatting; the caller decides where it goes.

#include <string>

#include "ga/run.h"

namespace swarmtune::ga {

struct ProgressView {
  std::uint64_t done = 0, total = 0;       // generations
  double best_fitness = 0.0;               // latest generation's best (training)
  double theta = 0.0, rho = 0.0;           // its genotype
  double simulations_per_second = 0.0;     // this session
  double eta_seconds = 0.0;                // remaining generations at this session's pace
  long simulations = 0;
};

ProgressView progress_view(const GenerationReport& report);

// "1h02m", "3m07s", "12s"; "?" for a non-finite or negative time.
std::string format_duration(double seconds);
// Without a leading '\r' or trailing newline; `width` is the bar's cells.
std::string progress_bar(const ProgressView& view, int width = 30);
std::string progress_line(const ProgressView& view);

}  // namespace swarmtune::ga
