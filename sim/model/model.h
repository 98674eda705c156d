#pragma once
// The mean-field model of the paper's equation 2, generalised to k resources:
//
//   dX_i/dt = −X_i Q_i(X_i) + μ_i (1 − X_i/S_i)(N − Σ_j X_j),   Q_i = θ / (1 + ρ (X_i/S_i)²)
//
// X_i individuals on resource i (capacity S_i), N in all, N − ΣX outside. θ is a rate in s⁻¹
// (a lone individual leaves after 1/θ s on average), ρ is dimensionless, μ_i is the rate in s⁻¹
// at which one outside individual meets resource i while it is empty.
//
// ModelConfig is what a user gives (radii in metres and the laws that turn them into S_i, μ_i);
// Model is the resolved, validated system that the ODE, the fixed-point search and the
// stochastic simulation share.

#include <cstddef>
#include <string>
#include <vector>

namespace swarmtune::sim::model {

// How μ_i scales with resource i's radius r_i, normalised on the capacity resource c:
// perimeter μ_i = μ (r_i/r_c) — a ballistic walker meets a convex body at a rate proportional to
// its perimeter (the paper's reference 44) — area μ_i = μ (r_i/r_c)², constant μ_i = μ.
enum class EntryLaw { perimeter, area, constant };

// How S_i follows from r_i. relative: S_c = N and S_i = N (r_i/r_c)² (capacity ∝ area, the
// capacity resource hosts exactly the group). packing: S_i = φ r_i² / b², the number of bodies of
// radius b that cover a share φ of the disc (independent of N; the capacity resource is then only
// the reference for μ).
enum class CapacityRule { relative, packing };

struct ModelConfig {
  int robots = 10;            // N, individuals
  std::vector<double> radii;  // m, one per resource; at least one
  int capacity_index = 0;     // resource (0-based) with S = N and μ_i = μ
  double theta = 0.01;        // s⁻¹, Amé et al. 2006
  double rho = 1667.0;        // dimensionless, Amé et al. 2006
  double mu = 0.001;          // s⁻¹, entry rate of the capacity resource, Amé et al.
  EntryLaw entry = EntryLaw::perimeter;
  CapacityRule capacity = CapacityRule::relative;
  double packing_fraction = 0.5;   // φ, packing rule only
  double body_radius = 0.035;      // m, b, packing rule only (an e-puck)
  std::vector<double> appears_at;  // s, per resource; empty = all present from t = 0
};

struct Model {
  int robots = 10;      // N
  double theta = 0.01;  // s⁻¹
  double rho = 1667.0;
  std::vector<double> capacity;    // S_i, individuals (real: only ratios X_i/S_i matter)
  std::vector<double> entry;       // μ_i, s⁻¹
  std::vector<double> appears_at;  // s, per resource (0 = present from the start)

  int resources() const { return static_cast<int>(capacity.size()); }
};

// Both throw std::invalid_argument naming the field, its value and what is allowed.
void validate(const ModelConfig& config);
void validate(const Model& model);

// Validated config → validated model.
Model make_model(const ModelConfig& config);

const char* to_string(EntryLaw law);
const char* to_string(CapacityRule rule);
// "perimeter" | "area" | "constant"; throws naming `field` otherwise.
EntryLaw parse_entry_law(const std::string& text, const std::string& field);
// "relative" | "packing"; throws naming `field` otherwise.
CapacityRule parse_capacity_rule(const std::string& text, const std::string& field);

// ---- The right-hand side, shared by the ODE, the fixed points and the tests ----

// Q_i(x), s⁻¹: per-individual leaving rate at resource i holding x individuals.
inline double leave_rate(const Model& m, int i, double x) {
  const double d = x / m.capacity[static_cast<std::size_t>(i)];
  return m.theta / (1.0 + m.rho * d * d);
}

// dX/dt at state x (size k) at time t; resources not yet present have zero derivative.
void derivative(const Model& m, double t, const double* x, double* dxdt);

// ∂F_i/∂X_j at x, all resources present (fixed points are analysed for the final system);
// row-major k×k into jac. With u = X_i/S_i and E = N − ΣX:
//   ∂F_i/∂X_i = −θ (1 − ρu²)/(1 + ρu²)² − μ_i E / S_i − μ_i (1 − u)
//   ∂F_i/∂X_j = −μ_i (1 − u)                                    (j ≠ i)
void jacobian(const Model& m, const double* x, double* jac);

}  // namespace swarmtune::sim::model
