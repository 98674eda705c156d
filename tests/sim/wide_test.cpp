// The AVX2 paths (sim/wide.h) against the code they stand for: the neighbour scan against the
// plain loop (the same kept indices in the same order, the same squared distances and the same
// nearest one) and the four front sensors against read_proximity, bit for bit.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "sim/rng.h"
#include "sim/scenario.h"
#include "sim/sensors.h"
#include "sim/wide.h"

namespace swarmtune::sim {
namespace {

TEST(Wide, ThePathNamesAndTheBestPathAreConsistent) {
  EXPECT_STREQ(to_string(Vectors::baseline), "baseline");
  EXPECT_STREQ(to_string(Vectors::avx2), "avx2");
  EXPECT_NO_THROW(set_vectors(Vectors::baseline));
  EXPECT_EQ(vectors(), Vectors::baseline);
  set_vectors(best_vectors());
  EXPECT_EQ(vectors(), best_vectors());
}

#if SWARMTUNE_WIDE_AVX2
struct Reference {
  std::vector<std::int32_t> kept;
  std::vector<double> d2;
  double nearest2 = std::numeric_limits<double>::infinity();
};

Reference scan(const std::vector<double>& x, const std::vector<double>& y, double xi, double yi, double reach2,
               int cap) {
  Reference r;
  for (std::size_t j = 0; j < x.size(); ++j) {
    const double dx = x[j] - xi, dy = y[j] - yi;
    const double d2 = dx * dx + dy * dy;
    r.d2.push_back(d2);
    if (d2 > 0.0 && d2 < r.nearest2) r.nearest2 = d2;
    if (d2 > 0.0 && d2 < reach2 && static_cast<int>(r.kept.size()) < cap)
      r.kept.push_back(static_cast<std::int32_t>(j));
  }
  return r;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(Wide, TheAvx2ScanEqualsThePlainLoopForEverySizeAndCap) {
  if (best_vectors() != Vectors::avx2) GTEST_SKIP() << "this CPU has no AVX2";
  Rng rng(7);
  int checked = 0, kept_any = 0, capped = 0;
  for (std::size_t n : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 50, 101}) {
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<double> x(n), y(n);
      for (std::size_t j = 0; j < n; ++j) {
        x[j] = rng.uniform() - 0.5;
        y[j] = rng.uniform() - 0.5;
      }
      // From one of the robots (d² = 0 is itself) or from a point that is none of them.
      const bool from_robot = n > 0 && trial % 2 == 0;
      const std::size_t me = from_robot ? static_cast<std::size_t>(trial) % n : 0;
      const double xi = from_robot ? x[me] : rng.uniform() - 0.5, yi = from_robot ? y[me] : rng.uniform() - 0.5;
      const double reach2 = 0.3 * rng.uniform();
      const int cap = trial % 3 == 0 ? 2 : static_cast<int>(n);
      const Reference want = scan(x, y, xi, yi, reach2, cap);
      std::vector<std::int32_t> kept(n + 1, -7);
      std::vector<double> d2(n + 1, -1.0);  // one past the end: a masked store must not touch it
      double nearest2 = 0.0;
      const int count =
          detail::scan_within_avx2(x.data(), y.data(), n, xi, yi, reach2, cap, d2.data(), kept.data(), nearest2);
      ASSERT_EQ(count, static_cast<int>(want.kept.size())) << "n = " << n << ", trial " << trial;
      for (int k = 0; k < count; ++k)
        EXPECT_EQ(kept[static_cast<std::size_t>(k)], want.kept[static_cast<std::size_t>(k)]);
      for (std::size_t j = 0; j < n; ++j) EXPECT_TRUE(same_bits(d2[j], want.d2[j])) << "n = " << n << ", j = " << j;
      EXPECT_EQ(d2[n], -1.0) << "n = " << n << ": wrote past the end";
      EXPECT_TRUE(same_bits(nearest2, want.nearest2)) << "n = " << n << ", trial " << trial;
      ++checked;
      kept_any += count > 0;
      capped += cap < static_cast<int>(n) && count == cap;
    }
  }
  // The cases exercised what they are there for.
  EXPECT_GT(kept_any, 100);
  EXPECT_GT(capped, 20);
  EXPECT_EQ(checked, 16 * 40);
}

// Four front sensors of a robot among neighbours at every distance and bearing (in range, beyond
// it, inside the cone, outside, behind), near the wall and away from it, noise on and off: the
// AVX2 readings are the scalar ones bit for bit, and the noise stream is left where the scalar
// path leaves it.
TEST(Wide, TheAvx2FrontReadingsEqualTheScalarOnesAndDrawTheSameNoise) {
  if (best_vectors() != Vectors::avx2) GTEST_SKIP() << "this CPU has no AVX2";
  Rng rng(11);
  int nonzero = 0, wall_seen = 0, compared = 0;
  for (const double noise : {0.0, 0.1}) {
    Scenario sc = figure4a_scenario();
    sc.sensors.ir_noise = noise;
    const SensorGeometry g(sc);
    const IrResponse response(sc.sensors);
    const std::array<int, 4> front = {0, 1, 6, 7};
    for (int trial = 0; trial < 400; ++trial) {
      const double radius = (sc.arena_radius - g.body_radius) * std::sqrt(rng.uniform());
      const double bearing = 2.0 * 3.141592653589793 * rng.uniform();
      const double x = radius * std::cos(bearing), y = radius * std::sin(bearing);
      const double heading = 2.0 * 3.141592653589793 * rng.uniform();
      const double c = std::cos(heading), s = std::sin(heading);
      const int count = static_cast<int>(rng.uniform() * 7.0);
      std::vector<double> ox(static_cast<std::size_t>(count)), oy(static_cast<std::size_t>(count));
      for (std::size_t j = 0; j < ox.size(); ++j) {
        const double d = 2.0 * g.body_radius + 1.3 * response.range() * rng.uniform();  // some beyond reach
        const double a = 2.0 * 3.141592653589793 * rng.uniform();
        ox[j] = x + d * std::cos(a);
        oy[j] = y + d * std::sin(a);
      }
      Rng scalar_noise(static_cast<std::uint64_t>(trial) + 1), wide_noise(static_cast<std::uint64_t>(trial) + 1);
      ProximityReadings want, got;
      read_proximity(g, response, x, y, c, s, ox.data(), oy.data(), count, &scalar_noise, want, front);
      detail::read_four_avx2(g, response, x, y, c, s, ox.data(), oy.data(), count, &wide_noise, got, front);
      for (int k : front) {
        const auto u = static_cast<std::size_t>(k);
        EXPECT_TRUE(same_bits(got.robots[u], want.robots[u])) << "trial " << trial << ", sensor " << k;
        EXPECT_TRUE(same_bits(got.wall[u], want.wall[u])) << "trial " << trial << ", sensor " << k;
        nonzero += want.robots[u] > 0.0;
        wall_seen += want.wall[u] > 0.0;
      }
      EXPECT_EQ(wide_noise.next(), scalar_noise.next()) << "trial " << trial << ": the noise draws differ";
      ++compared;
    }
  }
  EXPECT_EQ(compared, 800);
  EXPECT_GT(nonzero, 200);  // the readings were not all zero
  EXPECT_GT(wall_seen, 10);
}
#endif

}  // namespace
}  // namespace swarmtune::sim
