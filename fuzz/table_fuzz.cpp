// Fuzzes the experiment tables' resume reader (paper::parse_point_rows, what PointTable reads
// back before reusing a point): Figure 4C's choice columns or Figures 4D/5C's time columns, picked
// by the first byte; its low bit gives the rows the right header, since most inputs would fail
// the header check at once. Whatever is kept must be a fixed point: written out and read again it
// gives the same rows and nothing bad, and no row is both kept and counted bad.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

#include "experiments/paper/runs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace swarmtune;
  if (size == 0) return 0;
  const auto& columns = (data[0] & 2) ? paper::time_columns() : paper::choice_columns();
  const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string header = paper::point_table_text(columns, {});
  const std::string text = (data[0] & 1) ? header + std::string(body) : std::string(body);
  try {
    const paper::PointRows read = paper::parse_point_rows(text, columns);
    if (!read.header_matches && (!read.rows.empty() || read.bad != 0)) std::abort();
    if ((read.bad == 0) != read.first_bad.empty()) std::abort();
    std::size_t lines = 0;
    for (char c : text) lines += c == '\n';
    if (read.rows.size() + read.bad > lines + 1) std::abort();
    for (const auto& row : read.rows)
      if (row.size() != columns.size()) std::abort();
    if (read.header_matches) {
      const paper::PointRows again = paper::parse_point_rows(paper::point_table_text(columns, read.rows), columns);
      if (!again.header_matches || again.bad != 0 || again.rows != read.rows) std::abort();
    }
  } catch (const std::runtime_error&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
