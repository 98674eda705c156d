#pragma once
// Fixed points of equation 2 and their linear stability. Every fixed point lies in the feasible
// set {0 ≤ X_i ≤ S_i, ΣX ≤ N} (the flow keeps it invariant and points into it on its boundary),
// so damped Newton iterations are started from a grid over that set (random points for k > 3),
// kept inside it, and the converged points merged. Stability from the eigenvalues of the analytic
// Jacobian (Eigen::EigenSolver): stable when every real part is negative.

#include <complex>
#include <cstdint>
#include <vector>

#include "sim/model/model.h"

namespace swarmtune::sim::model {

enum class Stability { stable, unstable, marginal };
const char* to_string(Stability s);

struct FixedPoint {
  std::vector<double> x;                          // X_i*, individuals
  double outside = 0.0;                           // N − ΣX*
  std::vector<std::complex<double>> eigenvalues;  // s⁻¹, of the Jacobian at x, by descending real part
  Stability stability = Stability::marginal;
  double residual = 0.0;  // max_i |dX_i/dt| at x, individuals/s

  // The resource holding most individuals (lowest index on a tie).
  int favoured() const;
};

struct FixedPointOptions {
  int starts_per_axis = 0;       // grid starts per resource for k ≤ 3; 0 = 64, 24, 12 for k = 1, 2, 3
  int random_starts = 4000;      // starts for k > 3
  int max_iterations = 200;      // Newton iterations per start
  double merge_distance = 1e-6;  // relative to N: two points closer than this (max norm) are one
  std::uint64_t seed = 1;        // for the random starts
};

void validate(const FixedPointOptions& options);

// Every fixed point found, sorted by X_0 then X_1 ... ascending. All resources are taken present
// (the system a run ends in).
std::vector<FixedPoint> find_fixed_points(const Model& model, const FixedPointOptions& options = {});

// The eigenvalues of the Jacobian at x, sorted by descending real part.
std::vector<std::complex<double>> jacobian_eigenvalues(const Model& model, const std::vector<double>& x);

}  // namespace swarmtune::sim::model
