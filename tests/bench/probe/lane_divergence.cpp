// How often K trials run side by side (one SIMD lane a trial) would all need the same kind of
// work in one robot-step: the ceiling of an exact trials-in-lanes engine (results/history/PERFORMANCE.md,
// "Trials in SIMD lanes: the measured ceiling"). Not built by CMake: it needs the probe patch
// beside it, which makes step() record, per robot-step, a byte of which kinds of work it did.
//   git worktree add /tmp/probe HEAD && cd /tmp/probe && git apply tests/bench/probe/lane_divergence.patch
//   cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARMTUNE_BENCHMARKS=OFF && ninja -C build swarmtune_sim
//   g++ -std=c++20 -O2 -I. tests/bench/probe/lane_divergence.cpp build/sim/libswarmtune_sim.a -lz -lfmt -ltomlplusplus -o probe && ./probe
// A lane group must run a kind of work whenever any of its lanes needs it, masked for the others;
// the table gives, per kind, the fraction of a group's robot-steps that run it (K = 1: one trial).
#include <cstdio>
#include <cstdint>
#include <vector>
#include "sim/world.h"
#include "tests/bench/bench_scenarios.h"
namespace swarmtune::sim {
extern std::vector<std::uint8_t>* g_probe;
}
int main() {
  const int trials = 16;
  auto sc = swarmtune::bench::fig4a();
  std::vector<std::vector<std::uint8_t>> f(trials);
  for (int t = 0; t < trials; ++t) {
    swarmtune::sim::g_probe = &f[t];
    swarmtune::sim::simulate(sc, t + 1);
  }
  std::size_t len = f[0].size();
  for (auto& v : f)
    if (v.size() < len) len = v.size();
  const char* names[8] = {"ground recompute", "state event",           "gather",       "proximity read", "motion start",
                          "forward step",     "sweep with neighbours", "rotation step"};
  std::printf("robot-steps per trial %zu\n%-22s", len, "op \\ lanes K");
  for (int K : {1, 2, 4, 8}) std::printf("  K=%d  ", K);
  std::printf("\n");
  for (int b = 0; b < 8; ++b) {
    std::printf("%-22s", names[b]);
    for (int K : {1, 2, 4, 8}) {
      double any = 0;
      double cnt = 0;
      for (int g0 = 0; g0 + K <= trials; g0 += K)
        for (std::size_t k = 0; k < len; ++k) {
          bool a = false;
          for (int l = 0; l < K; ++l) a |= (f[g0 + l][k] >> b) & 1;
          any += a;
          cnt += 1;
        }
      std::printf(" %6.3f ", any / cnt);
    }
    std::printf("\n");
  }
  // both kinds of motion in one group (forward and rotation lanes mixed)
  std::printf("%-22s", "forward+rotation mix");
  for (int K : {1, 2, 4, 8}) {
    double mix = 0, cnt = 0;
    for (int g0 = 0; g0 + K <= trials; g0 += K)
      for (std::size_t k = 0; k < len; ++k) {
        bool fw = false, rt = false;
        for (int l = 0; l < K; ++l) {
          fw |= (f[g0 + l][k] >> 5) & 1;
          rt |= (f[g0 + l][k] >> 7) & 1;
        }
        mix += fw && rt;
        cnt += 1;
      }
    std::printf(" %6.3f ", mix / cnt);
  }
  std::printf("\n");
}
