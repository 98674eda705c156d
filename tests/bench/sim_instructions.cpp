// Instructions per robot-step of the simulator, for callgrind (this VM has no hardware counters):
//   valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_runs*'
//       ./build/tests/bench/sim_instructions fig4a 3
// then Ir of the run ÷ the robot-steps this program prints. One untimed run first pays the
// one-off start-up costs (the noise table), so only steady-state work is counted.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "sim/world.h"
#include "tests/bench/bench_scenarios.h"

namespace {

using swarmtune::sim::Scenario;

// rules empty: simulate(); otherwise simulate_shared() for all of them on each seed.
[[gnu::noinline]] double measured_runs(const Scenario& scenario, int runs,
                                       const std::vector<swarmtune::sim::LeaveRule>& rules) {
  double checksum = 0.0;
  for (int k = 0; k < runs; ++k) {
    const auto seed = static_cast<std::uint64_t>(k + 1);
    if (rules.empty()) {
      checksum += swarmtune::sim::simulate(scenario, seed).counts.back();
    } else {
      for (const auto& trace : swarmtune::sim::simulate_shared(scenario, seed, rules)) checksum += trace.counts.back();
    }
  }
  return checksum;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string name = argc > 1 ? argv[1] : "fig4a";
  const int runs = argc > 2 ? std::atoi(argv[2]) : 1;
  Scenario scenario;
  std::vector<swarmtune::sim::LeaveRule> rules;  // the shared set-ups: 64 rules a run
  if (name == "fig4a") scenario = swarmtune::bench::fig4a();
  else if (name == "fig4a-shared-first")
    scenario = swarmtune::bench::fig4a(), rules = swarmtune::bench::generation_rules(true);
  else if (name == "fig4a-shared-plateau")
    scenario = swarmtune::bench::fig4a(), rules = swarmtune::bench::generation_rules(false);
  else if (name == "fig4a-calibrated") scenario = swarmtune::bench::fig4a_calibrated();
  else if (name == "fig4a-calibrated-shared-first")
    scenario = swarmtune::bench::fig4a_calibrated(), rules = swarmtune::bench::generation_rules(true);
  else if (name == "table1") scenario = swarmtune::bench::table1_100();
  else if (name == "table1-calibrated") scenario = swarmtune::bench::table1_100_calibrated();
  else if (name == "n1000") scenario = swarmtune::bench::swarm_1000();
  else {
    std::fprintf(stderr,
                 "sim_instructions: unknown set-up '%s' (allowed: fig4a, fig4a-shared-first, fig4a-shared-plateau, "
                 "fig4a-calibrated, fig4a-calibrated-shared-first, table1, table1-calibrated, n1000)\n",
                 name.c_str());
    return 2;
  }
  if (runs < 1 || runs > 1000) {
    std::fprintf(stderr, "sim_instructions: runs = %d (allowed: 1 to 1000)\n", runs);
    return 2;
  }
  Scenario warm = scenario;
  warm.duration = 10.0;
  swarmtune::sim::simulate(warm, 1);  // outside measured_runs: not counted
  const double checksum = measured_runs(scenario, runs, rules);
  const double robot_steps = static_cast<double>(runs) * static_cast<double>(std::max<std::size_t>(1, rules.size())) *
                             scenario.robots * std::round(scenario.duration / scenario.control_step);
  std::printf("%s: %d runs, %.0f robot-steps (checksum %g)\n", name.c_str(), runs, robot_steps, checksum);
  return 0;
}
