#pragma once
// The fitness landscape on a (θ, log10 ρ) grid: the grid, and the CSV that `swarmtune landscape`
// writes and resumes from. One row per grid point:
//   i,j,theta,log10_rho,rho,fitness,ci_low,ci_high,n,s,d,c,valid,simulations,fitness_<variant>...
// (i indexes θ, j indexes log10 ρ). Resuming skips the (i, j) already present. An
// N-dimensional space adds one column per further parameter after rho, and a 2-D slice of it may
// put i and j on any two of its parameters (LandscapeColumns).

#include <functional>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"

namespace swarmtune::ga {

struct GridAxis {
  double from = 0.0;
  double to = 1.0;
  int points = 2;  // ≥ 1; with 1 the axis is just `from`

  double value(int k) const;  // from + (to − from)·k/(points − 1)
};

// "A:B:N" → {A, B, N}; throws std::invalid_argument naming `flag`, the text and the form.
GridAxis parse_axis(std::string_view text, std::string_view flag);

// `extra`: the names of an N-dimensional space's further parameters (ga/space.h), one column
// each (the value) after rho; empty for the paper's (θ, ρ), whose header is unchanged. A row
// writes e.candidate.extra's values there.
std::string landscape_header(const fitness::Protocol& protocol, const std::vector<std::string>& extra = {});
std::string landscape_row(int i, int j, double log10_rho, const fitness::Evaluation& e);

// Which columns hold the grid's two axes (i's and j's), and how a grid value (gene units) reads
// in that column: the default is θ (column 2) and log10 ρ (column 3), both as they are. A slice
// along another parameter names its column (5 + k for the k-th further parameter) and its value
// (Parameter::value: 10^gene under a log scale, rounded for an integer).
struct LandscapeColumns {
  std::size_t x = 2, y = 3;
  std::function<double(double)> x_value, y_value;  // empty: the grid value itself
  // The protocol's longest run T (s): a row's s and d (times within the run) may not exceed it.
  double duration = std::numeric_limits<double>::infinity();
};

// Rows of an existing landscape CSV: the header must equal `header` (else std::runtime_error
// naming the file), returns the (i, j) it holds and the text of its complete rows (a torn last
// line, without its newline, is dropped). Every row is checked before it is kept: as many fields
// as the header, (i, j) on the grid and not seen before, θ and log10 ρ the grid's values there,
// every other field a number, and the fitness columns' contents: fitness, ci_low, ci_high, n, c
// and fitness_VARIANT in [0, 1] (NaN only where valid = 0), s and d in [0, duration], valid 0 or
// 1, simulations a whole number; anything else throws naming the file, the line and the field.
struct LandscapeFile {
  std::set<std::pair<int, int>> done;
  std::string rows;
  long simulations = 0;  // the rows' simulations column, summed: what the kept points cost
};
LandscapeFile read_landscape(const std::string& path, const std::string& header, const GridAxis& theta,
                             const GridAxis& log_rho, const LandscapeColumns& columns = {});
// The same on text already read (`path` names it in messages); what the fuzzer drives.
LandscapeFile parse_landscape(std::string_view text, const std::string& path, const std::string& header,
                              const GridAxis& theta, const GridAxis& log_rho, const LandscapeColumns& columns = {});

// The meta file beside a landscape (landscape.csv.meta.json): the run's identity (protocol,
// seed, engine, grid, round, stream) plus wall_s and simulations so far, with a format and a
// checksum over the rest. Files from before the checksum (no "format") are read without it.
struct LandscapeMeta {
  nlohmann::json identity;  // without wall_s, simulations, format, checksum
  double wall_s = 0.0;
  long simulations = 0;
};
// Throws std::runtime_error naming `path` and what is wrong.
LandscapeMeta parse_landscape_meta(std::string_view text, const std::string& path);
// `state` (identity + wall_s + simulations) with format and checksum, as the file's text.
std::string landscape_meta_text(nlohmann::json state);
// Whether two identities name the same landscape: equal, with the grid flags ("theta", "log_rho")
// compared by value, so "0:1.0:3" and "0:1:3" are one grid.
bool same_landscape(const nlohmann::json& a, const nlohmann::json& b);

// Most grid points a landscape may have (θ points × log10 ρ points).
inline constexpr long kMaxGridPoints = 1'000'000;

}  // namespace swarmtune::ga
