#pragma once
// `swarmtune landscape --shard I/N` and `--merge`: a grid split over N independent processes (a
// Slurm job array, no MPI), then joined into the file one process would have written. Shard I
// holds the points whose flat index i · (log-rho points) + j is I modulo N, so every shard gets
// a share of each θ row; every point is evaluated on round 0's trials whichever shard runs it
// (common random numbers, which --shard therefore requires), so the merged rows are the
// unsharded run's.

#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "ga/landscape.h"

namespace swarmtune::cli {

struct Shard {
  int index = 0;  // I in [0, N)
  int count = 1;  // N ≥ 1; 1 = the whole grid
  bool holds(int i, int j, int log_rho_points) const {
    return (static_cast<long long>(i) * log_rho_points + j) % count == index;
  }
  std::string text() const;  // "I/N"
};

// "I/N" with 0 <= I < N <= 100000; throws std::invalid_argument naming --shard and the text.
Shard parse_shard(std::string_view text);

// The rows of shard files made by one landscape (their metas, less wall_s, simulations and
// shard, must equal `identity`; each header must be `header`), by (i, j). Throws naming the file
// for a foreign file and the point for two files that disagree on it.
struct MergedRows {
  std::map<std::pair<int, int>, std::string> rows;  // each with its newline
  double wall_s = 0.0;                              // summed over the shards
  long simulations = 0;
};
// Each shard's rows are checked against the grid (ga::read_landscape) as a resumed file's are.
MergedRows merge_shards(const std::vector<std::string>& files, const nlohmann::json& identity,
                        const std::string& header, const ga::GridAxis& theta, const ga::GridAxis& log_rho);

}  // namespace swarmtune::cli
