// simulate_shared against one run per rule at 100 and 1000 robots (Table 1's density), CPU time
// of this process, 16 rules drawn like a first generation ("first") or a plateau population:
// results/history/PERFORMANCE.md, "Shared runs". Not built by CMake:
//   g++ -std=c++20 -O3 -I. tests/bench/probe/shared_sizes.cpp build/sim/libswarmtune_sim.a \
//       -lz -lfmt -ltomlplusplus -o shared_sizes && ./shared_sizes first && ./shared_sizes plateau
// "check 0" says the traces' last counts summed the same both ways.
#include <chrono>
#include <cstdio>
#include <ctime>
#include "sim/world.h"
#include "tests/bench/bench_scenarios.h"
using namespace swarmtune;
static double cpu() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
int main(int argc, char** argv) {
  const bool spread = argc > 1 && argv[1][0] == 'f';
  for (const char* name : {"table1_100 (900 s)", "n1000 (120 s)"}) {
    sim::Scenario sc = name[0] == 't' ? bench::table1_100() : bench::swarm_1000();
    sc.duration = name[0] == 't' ? 900.0 : 120.0;
    auto rules = bench::generation_rules(spread, 16);
    double t0 = cpu();
    double sum = 0;
    for (auto& r : rules) {
      sim::Scenario s = sc;
      s.controller.theta = r.theta;
      s.controller.rho = r.rho;
      sum += sim::simulate(s, 5).counts.back();
    }
    double t1 = cpu();
    for (auto& t : sim::simulate_shared(sc, 5, rules)) sum -= t.counts.back();
    double t2 = cpu();
    std::printf("%s, 16 rules (%s): one by one %.2f s CPU, shared %.2f s (check %g)\n", name,
                spread ? "first generation" : "plateau", t1 - t0, t2 - t1, sum);
  }
}
