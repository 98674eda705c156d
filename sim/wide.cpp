// The AVX2 path of the neighbour scan (sim/wide.h), and which path new worlds use.

#include "sim/wide.h"

#include <atomic>
#include <limits>
#include <stdexcept>
#include <string>

#if SWARMTUNE_WIDE_AVX2
#include <immintrin.h>
#endif

namespace swarmtune::sim {

namespace {

Vectors detect() {
#if SWARMTUNE_WIDE_AVX2
  return __builtin_cpu_supports("avx2") ? Vectors::avx2 : Vectors::baseline;
#else
  return Vectors::baseline;
#endif
}

std::atomic<Vectors>& chosen() {
  static std::atomic<Vectors> path{best_vectors()};
  return path;
}

}  // namespace

const char* to_string(Vectors vectors) { return vectors == Vectors::avx2 ? "avx2" : "baseline"; }

Vectors best_vectors() {
  static const Vectors best = detect();
  return best;
}

Vectors vectors() { return chosen().load(std::memory_order_relaxed); }

void set_vectors(Vectors path) {
  if (path == Vectors::avx2 && best_vectors() != Vectors::avx2)
    throw std::invalid_argument(std::string("set_vectors: this CPU cannot run the ") + to_string(path) +
                                " path (it has: " + to_string(best_vectors()) + ")");
  chosen().store(path, std::memory_order_relaxed);
}

#if SWARMTUNE_WIDE_AVX2
namespace detail {

// One block of four robots, robot index(l) in lane l: the lanes of `valid` whose d² is another
// robot's go into the running minimum, and those within reach into kept, lane by lane.
template <class Index>
[[gnu::target("avx2"), gnu::always_inline]] inline void take_block(__m256d d2, __m256d valid, __m256d reach, int cap,
                                                                   std::int32_t* kept, int& count, __m256d& nearest,
                                                                   Index index) {
  // d² = 0 only for the robot at (xi, yi) itself (hard discs never coincide).
  const __m256d inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256d other = _mm256_and_pd(_mm256_cmp_pd(d2, _mm256_setzero_pd(), _CMP_GT_OQ), valid);
  nearest = _mm256_min_pd(nearest, _mm256_blendv_pd(inf, d2, other));
  auto mask = static_cast<unsigned>(_mm256_movemask_pd(_mm256_and_pd(other, _mm256_cmp_pd(d2, reach, _CMP_LT_OQ))));
  for (; mask != 0 && count < cap; mask &= mask - 1) kept[count++] = index(__builtin_ctz(mask));
}

[[gnu::target("avx2"), gnu::always_inline]] inline double lowest(__m256d v) {
  __m128d m = _mm_min_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  m = _mm_min_sd(m, _mm_unpackhi_pd(m, m));
  return _mm_cvtsd_f64(m);
}

[[gnu::target("avx2"), gnu::always_inline]] inline __m256d squared_distance(__m256d x, __m256d y, __m256d xi,
                                                                            __m256d yi) {
  const __m256d dx = _mm256_sub_pd(x, xi), dy = _mm256_sub_pd(y, yi);
  return _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
}

// Four robots per instruction; the last one to three through masked loads, their other lanes
// masked out of the answer.
[[gnu::target("avx2")]] int scan_within_avx2(const double* __restrict px, const double* __restrict py, std::size_t n,
                                             double xi, double yi, double reach2, int cap, double* __restrict d2s,
                                             std::int32_t* __restrict kept, double& nearest2) {
  const __m256d x = _mm256_set1_pd(xi), y = _mm256_set1_pd(yi), reach = _mm256_set1_pd(reach2);
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  __m256d nearest = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  int count = 0;
  std::size_t j = 0;
  for (; j + 4 <= n; j += 4) {
    const __m256d d2 = squared_distance(_mm256_loadu_pd(px + j), _mm256_loadu_pd(py + j), x, y);
    _mm256_storeu_pd(d2s + j, d2);
    take_block(d2, all, reach, cap, kept, count, nearest, [j](int l) { return static_cast<std::int32_t>(j) + l; });
  }
  if (j < n) {
    const auto left = static_cast<long long>(n - j);
    const __m256i lanes = _mm256_cmpgt_epi64(_mm256_set1_epi64x(left), _mm256_setr_epi64x(0, 1, 2, 3));
    const __m256d d2 = squared_distance(_mm256_maskload_pd(px + j, lanes), _mm256_maskload_pd(py + j, lanes), x, y);
    _mm256_maskstore_pd(d2s + j, lanes, d2);
    take_block(d2, _mm256_castsi256_pd(lanes), reach, cap, kept, count, nearest,
               [j](int l) { return static_cast<std::int32_t>(j) + l; });
  }
  nearest2 = lowest(nearest);
  return count;
}

// update_grid's check (sim/neighbours.h), four robots at a time: the clamp taken on the scaled
// coordinate before truncation gives cell_of's cell exactly, as its SSE2 pairs say.
[[gnu::target("avx2")]] std::size_t first_moved_avx2(const double* __restrict px, const double* __restrict py,
                                                     const std::int32_t* __restrict robot_cell, std::size_t from,
                                                     std::size_t n, double origin, double inv, double last,
                                                     double side) {
  const __m256d vorigin = _mm256_set1_pd(origin), vinv = _mm256_set1_pd(inv), zero = _mm256_setzero_pd();
  const __m256d vlast = _mm256_set1_pd(last), vside = _mm256_set1_pd(side);
  std::size_t i = from;
  for (; i + 4 <= n; i += 4) {
    const __m256d fx =
        _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(_mm256_loadu_pd(px + i), vorigin), vinv), zero), vlast);
    const __m256d fy =
        _mm256_min_pd(_mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(_mm256_loadu_pd(py + i), vorigin), vinv), zero), vlast);
    const __m256d cx = _mm256_cvtepi32_pd(_mm256_cvttpd_epi32(fx)), cy = _mm256_cvtepi32_pd(_mm256_cvttpd_epi32(fy));
    const __m128i cells = _mm256_cvttpd_epi32(_mm256_add_pd(_mm256_mul_pd(cy, vside), cx));
    const __m128i held = _mm_loadu_si128(reinterpret_cast<const __m128i*>(robot_cell + i));
    const int same = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(cells, held)));
    if (same != 0xF) return i + static_cast<std::size_t>(__builtin_ctz(static_cast<unsigned>(~same)));
  }
  return i;
}

// The four sensors' axes and positions in lanes; then, neighbour by neighbour in order, each
// lane's term of read_proximity's sum (the same tests, the response's table interpolation through
// gathers, the aperture factor), added where the scalar loop would add it: a lane that skips adds
// +0, which leaves a sum of non-negative terms unchanged. The wall and the noise are the scalar
// tail's (finish_reading), sensor by sensor, so the draws come in the same order.
[[gnu::target("avx2")]] void read_four_avx2(const SensorGeometry& g, const IrResponse& response, double x, double y,
                                            double c, double s, const double* ox, const double* oy, int count,
                                            Rng* noise_rng, ProximityReadings& out, const std::array<int, 4>& sensors) {
  const double r = g.body_radius;
  const double reach = response.range();
  const bool wall_in_range = x * x + y * y >= g.wall_clear2;
  const auto k = [&](int l) { return static_cast<std::size_t>(sensors[static_cast<std::size_t>(l)]); };
  const __m256d cb = _mm256_setr_pd(g.cb[k(0)], g.cb[k(1)], g.cb[k(2)], g.cb[k(3)]);
  const __m256d sb = _mm256_setr_pd(g.sb[k(0)], g.sb[k(1)], g.sb[k(2)], g.sb[k(3)]);
  const __m256d vc = _mm256_set1_pd(c), vs = _mm256_set1_pd(s), vr = _mm256_set1_pd(r);
  const __m256d ux = _mm256_sub_pd(_mm256_mul_pd(vc, cb), _mm256_mul_pd(vs, sb));
  const __m256d uy = _mm256_add_pd(_mm256_mul_pd(vs, cb), _mm256_mul_pd(vc, sb));
  const __m256d px = _mm256_add_pd(_mm256_set1_pd(x), _mm256_mul_pd(vr, ux));
  const __m256d py = _mm256_add_pd(_mm256_set1_pd(y), _mm256_mul_pd(vr, uy));
  const double far = reach + r;
  const __m256d far2 = _mm256_set1_pd(far * far), cos_aperture = _mm256_set1_pd(g.cos_aperture);
  const __m256d open = _mm256_set1_pd(1.0 - g.cos_aperture), range = _mm256_set1_pd(reach);
  const __m256d inv_step = _mm256_set1_pd(response.inv_step()), zero = _mm256_setzero_pd();
  const __m256d every = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  const double* const table = response.table();
  __m256d sum = zero;
  for (int j = 0; j < count; ++j) {
    const __m256d wx = _mm256_sub_pd(_mm256_set1_pd(ox[j]), px);
    const __m256d wy = _mm256_sub_pd(_mm256_set1_pd(oy[j]), py);
    const __m256d dist2 = _mm256_add_pd(_mm256_mul_pd(wx, wx), _mm256_mul_pd(wy, wy));
    const __m256d near = _mm256_cmp_pd(dist2, far2, _CMP_NGE_UQ);  // not dist2 >= far²
    if (_mm256_movemask_pd(near) == 0) continue;
    const __m256d dist = _mm256_sqrt_pd(dist2);
    const __m256d along = _mm256_add_pd(_mm256_mul_pd(wx, ux), _mm256_mul_pd(wy, uy));
    const __m256d seen = _mm256_and_pd(near, _mm256_cmp_pd(along, _mm256_mul_pd(dist, cos_aperture), _CMP_NLE_UQ));
    if (_mm256_movemask_pd(seen) == 0) continue;
    // response(dist − r): 0 from the range on; below it the table, at index 0 in the lanes that
    // read nothing, so that every gather stays inside the table.
    const __m256d d = _mm256_sub_pd(dist, vr);
    const __m256d in_range = _mm256_cmp_pd(d, range, _CMP_NGE_UQ);  // not d >= range
    const __m256d clamped = _mm256_blendv_pd(d, zero, _mm256_cmp_pd(d, zero, _CMP_LT_OQ));
    const __m256d u = _mm256_and_pd(_mm256_mul_pd(clamped, inv_step), _mm256_and_pd(seen, in_range));
    const __m128i cell = _mm256_cvttpd_epi32(u);
    const __m256d f = _mm256_sub_pd(u, _mm256_cvtepi32_pd(cell));
    const __m256d lo = _mm256_mask_i32gather_pd(zero, table, cell, every, 8);
    const __m256d hi = _mm256_mask_i32gather_pd(zero, table + 1, cell, every, 8);
    const __m256d reading = _mm256_and_pd(_mm256_add_pd(lo, _mm256_mul_pd(f, _mm256_sub_pd(hi, lo))), in_range);
    // aperture_factor(along / dist): 0 where cos α ≤ cos a.
    const __m256d cos_alpha = _mm256_div_pd(along, dist);
    const __m256d factor = _mm256_andnot_pd(_mm256_cmp_pd(cos_alpha, cos_aperture, _CMP_LE_OQ),
                                            _mm256_div_pd(_mm256_sub_pd(cos_alpha, cos_aperture), open));
    sum = _mm256_add_pd(sum, _mm256_and_pd(_mm256_mul_pd(reading, factor), seen));
  }
  alignas(32) double from_robots[4], ax[4], ay[4], sx[4], sy[4];
  _mm256_store_pd(from_robots, sum);
  _mm256_store_pd(ax, ux);
  _mm256_store_pd(ay, uy);
  _mm256_store_pd(sx, px);
  _mm256_store_pd(sy, py);
  for (int l = 0; l < 4; ++l)
    finish_reading(g, response, k(l), sx[l], sy[l], ax[l], ay[l], wall_in_range, from_robots[l], noise_rng, out);
}

}  // namespace detail
#endif

}  // namespace swarmtune::sim
