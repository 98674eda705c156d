#include "sim/trace.h"

#include <cmath>

#include <fmt/format.h>

namespace swarmtune::sim {

std::string trace_to_csv(const OccupancyTrace& trace) {
  std::string out = "t,outside";
  for (int i = 0; i < trace.resources; ++i) out += fmt::format(",r{}", i);
  out += '\n';
  const std::size_t columns = trace.columns();
  for (std::size_t row = 0; row < trace.samples(); ++row) {
    out += fmt::format("{}", trace.times[row]);  // shortest text that reads back exactly
    for (std::size_t c = 0; c < columns; ++c) {
      const double v = trace.counts[row * columns + c];
      if (v == std::floor(v) && std::fabs(v) < 1e15) out += fmt::format(",{}", static_cast<long long>(v));
      else out += fmt::format(",{:.6g}", v);
    }
    out += '\n';
  }
  return out;
}

}  // namespace swarmtune::sim
