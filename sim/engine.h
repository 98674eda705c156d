#pragma once
// An engine turns (scenario, seed) into an occupancy trace. The robot simulator and the
// mean-field models are engines; fitness, GA and figures only ever see traces.

#include <concepts>
#include <cstdint>
#include <functional>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include "sim/scenario.h"
#include "sim/trace.h"

namespace swarmtune::sim {

// The two numbers of the leave rule Q = θ / (1 + ρD²) (ControllerParams::theta, rho).
struct LeaveRule {
  double theta = 1.0;
  double rho = 600.0;
};

// Must be callable concurrently from many threads (no shared mutable state).
struct Engine {
  using Run = std::function<OccupancyTrace(const Scenario& scenario, std::uint64_t seed)>;
  // Optional: one seed's runs for several leave rules at once. Result k must equal
  // run(scenario with rules[k], seed) byte for byte; an engine that can share the work between
  // them (sim/world.h, simulate_shared) offers it, and the evaluator then hands it every
  // candidate of a common-random-numbers trial together.
  using RunShared = std::function<std::vector<OccupancyTrace>(const Scenario& scenario, std::uint64_t seed,
                                                              std::span<const LeaveRule> rules)>;

  Run run;
  RunShared run_shared;

  Engine() = default;
  // Any callable with run's signature is an engine without the shared form.
  template <class F>
  requires(!std::same_as<std::remove_cvref_t<F>, Engine> &&
           std::is_invocable_r_v<OccupancyTrace, const F&, const Scenario&, std::uint64_t>) Engine(F f)
      : run(std::move(f)) {}  // NOLINT(google-explicit-constructor): a lambda is an engine
  Engine(Run r, RunShared shared) : run(std::move(r)), run_shared(std::move(shared)) {}

  OccupancyTrace operator()(const Scenario& scenario, std::uint64_t seed) const { return run(scenario, seed); }
  explicit operator bool() const { return static_cast<bool>(run); }
};

// The fixed-timestep e-puck simulator (sim/world.h), with its shared form.
Engine robot_engine();

}  // namespace swarmtune::sim
