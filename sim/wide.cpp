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

}  // namespace detail
#endif

}  // namespace swarmtune::sim
