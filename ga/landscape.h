#pragma once
// The fitness landscape on a (θ, log10 ρ) grid: the grid, and the CSV that `swarmtune landscape`
// writes and resumes from. One row per grid point:
//   i,j,theta,log10_rho,rho,fitness,ci_low,ci_high,n,s,d,c,valid,simulations,fitness_<variant>...
// (i indexes θ, j indexes log10 ρ). Resuming skips the (i, j) already present.

#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"

namespace swarmtune::ga {

struct GridAxis {
  double from = 0.0;
  double to = 1.0;
  int points = 2;          // ≥ 1; with 1 the axis is just `from`

  double value(int k) const;   // from + (to − from)·k/(points − 1)
};

// "A:B:N" → {A, B, N}; throws std::invalid_argument naming `flag`, the text and the form.
GridAxis parse_axis(std::string_view text, std::string_view flag);

std::string landscape_header(const fitness::Protocol& protocol);
std::string landscape_row(int i, int j, double log10_rho, const fitness::Evaluation& e);

// Rows of an existing landscape CSV: the header must equal `header` (else std::runtime_error
// naming the file), returns the (i, j) it holds and the text of its complete rows (a torn last
// line, without its newline, is dropped).
struct LandscapeFile {
  std::set<std::pair<int, int>> done;
  std::string rows;
};
LandscapeFile read_landscape(const std::string& path, const std::string& header);

}  // namespace swarmtune::ga
