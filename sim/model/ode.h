#pragma once
// Deterministic integration of equation 2: an adaptive Dormand–Prince 5(4) Runge–Kutta with
// local error control (Hairer, Nørsett & Wanner, Solving ODEs I, §II.4–5). The Jacobian's
// entries are bounded by θ + μ_i (1 + N/S_i) s⁻¹ (see model.h) — about 0.01–0.1 s⁻¹ at the
// Amé et al. rates — so the system is not stiff and an explicit method with error control fits.

#include <span>
#include <vector>

#include "sim/model/model.h"
#include "sim/trace.h"

namespace swarmtune::sim::model {

struct OdeOptions {
  double rtol = 1e-8;           // relative tolerance per component
  double atol = 1e-10;          // absolute tolerance, individuals
  double max_step = 0.0;        // s; 0 = no limit
  long max_steps = 10'000'000;  // accepted + rejected steps before giving up (throws)
};

void validate(const OdeOptions& options);

struct OdeStats {
  long accepted = 0;
  long rejected = 0;
  long evaluations = 0;  // right-hand-side evaluations
};

// X(t1) from X(t0) = x0. Resources appear at their appears_at (the right-hand side is
// discontinuous there, so the integration stops at every appearance time). Each accepted step is
// projected onto the feasible set {X_i ≥ 0, ΣX ≤ N}: the exact flow never leaves it, so the
// projection only removes round-off and truncation error of order the tolerance.
std::vector<double> integrate_to(const Model& model, std::vector<double> x0, double t0, double t1,
                                 const OdeOptions& options = {}, OdeStats* stats = nullptr);

// The expected-count occupancy trace from everyone outside (or from x0, one value per resource),
// sampled at 0, p, 2p, ... ≤ duration by the method's 4th-order dense output (the steps follow
// the error control, not the sample grid). Column 0 = N − ΣX. `target` is copied into the trace.
OccupancyTrace integrate_trace(const Model& model, double duration, double sample_period, int target,
                               const OdeOptions& options = {}, std::span<const double> x0 = {},
                               OdeStats* stats = nullptr);

// Sample times 0, p, 2p, ... ≤ duration (a tolerance of 1e-9 p at the end), shared by ODE and SSA.
std::vector<double> sample_times(double duration, double sample_period);

}  // namespace swarmtune::sim::model
