#pragma once
// Wider vectors where the CPU has them. The neighbour scan (the gather and the proximity count of
// a group small enough to scan whole, sim/neighbours.h), the cells' check for robots that changed
// cell, and the front IR sensors' sums over the neighbours (sim/sensors.h) have a second path in
// AVX2, four robots or four sensors per instruction, chosen once at run time; the baseline path (SSE2, part of every x86-64) stays the
// reference. Both give the same bytes: the same IEEE products and sums in the same lanes, no fused
// multiply-add, and a minimum that is exact in any order (tests/sim/wide_test.cpp, and the golden
// hashes on every path in tests/sim/golden_test.cpp).

#include <array>
#include <cstddef>
#include <cstdint>

#include "sim/rng.h"
#include "sim/sensors.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SWARMTUNE_WIDE_AVX2 1
#else
#define SWARMTUNE_WIDE_AVX2 0
#endif

namespace swarmtune::sim {

enum class Vectors : std::uint8_t { baseline = 0, avx2 = 1 };

const char* to_string(Vectors vectors);
// The widest path this CPU runs.
Vectors best_vectors();
// The path that worlds made from now on use: best_vectors() unless set_vectors chose another.
Vectors vectors();
// For tests and benchmarks that compare the paths. Throws std::invalid_argument for a path this
// CPU cannot run.
void set_vectors(Vectors vectors);

namespace detail {

#if SWARMTUNE_WIDE_AVX2
// The robots j < n with 0 < d² < reach2 from (xi, yi), d² = (px[j] − xi)² + (py[j] − yi)², into
// kept in increasing order (the first `cap` of them); d² of every j into d2s; the smallest d² > 0
// into nearest2 (infinity if none). Returns how many were kept. The AVX2 twin of the scan in
// sim/neighbours.h; call it only where best_vectors() is avx2.
int scan_within_avx2(const double* px, const double* py, std::size_t n, double xi, double yi, double reach2, int cap,
                     double* d2s, std::int32_t* kept, double& nearest2);

// Checking robots from `from` on, four at a time while four fit before n: the first robot i whose
// cell by cell_of's rule (x, y less origin, times inv, clamped to [0, last], truncated; cy·side +
// cx) is not robot_cell[i], or else where the checks stopped (the first block that did not fit).
std::size_t first_moved_avx2(const double* px, const double* py, const std::int32_t* robot_cell, std::size_t from,
                             std::size_t n, double origin, double inv, double last, double side);

// read_proximity(geometry, response, x, y, c, s, ox, oy, count, noise_rng, out, sensors) for four
// sensors, one per lane: the same readings and the same noise draws in the same order.
void read_four_avx2(const SensorGeometry& geometry, const IrResponse& response, double x, double y, double c, double s,
                    const double* ox, const double* oy, int count, Rng* noise_rng, ProximityReadings& out,
                    const std::array<int, 4>& sensors);
#endif

}  // namespace detail
}  // namespace swarmtune::sim
