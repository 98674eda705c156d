#include "sim/model/fixed_points.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "sim/rng.h"

namespace swarmtune::sim::model {
namespace {

using Vec = Eigen::VectorXd;
using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The final system: every resource present.
Vec residual(const Model& m, const Vec& x) {
  Vec f(x.size());
  derivative(m, std::numeric_limits<double>::infinity(), x.data(), f.data());
  return f;
}

bool feasible(const Model& m, const Vec& x) {
  const double n = static_cast<double>(m.robots);
  double total = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double cap = m.capacity[static_cast<std::size_t>(i)];
    if (x[i] < 0.0 || x[i] > cap * (1.0 + 1e-12)) return false;
    total += x[i];
  }
  return total <= n * (1.0 + 1e-12);
}

// Damped Newton from x, kept inside the feasible set: the full step is halved until the point is
// feasible and the residual's max norm does not grow. Returns true on convergence.
bool newton(const Model& m, Vec& x, int max_iterations, double f_scale) {
  const double n = static_cast<double>(m.robots);
  const Eigen::Index k = x.size();
  Mat jac(k, k);
  Vec f = residual(m, x);
  for (int it = 0; it < max_iterations; ++it) {
    jacobian(m, x.data(), jac.data());
    Eigen::PartialPivLU<Mat> lu(jac);
    if (!(std::fabs(lu.determinant()) > 1e-300)) return false;
    const Vec dx = lu.solve(-f);
    if (!dx.allFinite()) return false;
    double alpha = 1.0;
    Vec trial = x + dx;
    Vec ft;
    const double fnorm = f.cwiseAbs().maxCoeff();
    for (int halvings = 0;; ++halvings) {
      if (feasible(m, trial)) {
        ft = residual(m, trial);
        if (ft.cwiseAbs().maxCoeff() <= fnorm * (1.0 + 1e-9) || halvings > 40) break;
      } else if (halvings > 40) {
        return false;
      }
      alpha *= 0.5;
      trial = x + alpha * dx;
    }
    const double moved = (alpha * dx).cwiseAbs().maxCoeff();
    x = trial;
    f = ft;
    if (moved <= 1e-13 * n && f.cwiseAbs().maxCoeff() <= 1e-9 * f_scale) return true;
    if (f.cwiseAbs().maxCoeff() <= 1e-14 * f_scale) return true;
  }
  return f.cwiseAbs().maxCoeff() <= 1e-9 * f_scale;
}

}  // namespace

const char* to_string(Stability s) {
  switch (s) {
    case Stability::stable: return "stable";
    case Stability::unstable: return "unstable";
    case Stability::marginal: return "marginal";
  }
  return "?";
}

int FixedPoint::favoured() const { return static_cast<int>(std::max_element(x.begin(), x.end()) - x.begin()); }

void validate(const FixedPointOptions& o) {
  const auto bad = [](const char* field, double v, const char* allowed) {
    throw std::invalid_argument(fmt::format("{} = {}: {}", field, v, allowed));
  };
  if (o.starts_per_axis < 0 || o.starts_per_axis > 1000)
    bad("starts_per_axis", o.starts_per_axis, "must be in [0, 1000] (0 = automatic)");
  if (o.random_starts < 1) bad("random_starts", o.random_starts, "must be >= 1");
  if (o.max_iterations < 1) bad("max_iterations", o.max_iterations, "must be >= 1");
  if (!std::isfinite(o.merge_distance) || !(o.merge_distance > 0.0) || o.merge_distance >= 1.0)
    bad("merge_distance", o.merge_distance, "must be in (0, 1) (relative to N)");
}

std::vector<std::complex<double>> jacobian_eigenvalues(const Model& m, const std::vector<double>& x) {
  const Eigen::Index k = m.resources();
  Mat jac(k, k);
  jacobian(m, x.data(), jac.data());
  Eigen::EigenSolver<Eigen::MatrixXd> solver(Eigen::MatrixXd(jac), /*computeEigenvectors=*/false);
  if (solver.info() != Eigen::Success) throw std::runtime_error("model: eigenvalue computation did not converge");
  std::vector<std::complex<double>> ev(solver.eigenvalues().begin(), solver.eigenvalues().end());
  std::sort(ev.begin(), ev.end(),
            [](auto a, auto b) { return a.real() > b.real() || (a.real() == b.real() && a.imag() > b.imag()); });
  return ev;
}

std::vector<FixedPoint> find_fixed_points(const Model& m, const FixedPointOptions& options) {
  validate(m);
  validate(options);
  const int k = m.resources();
  const double n = static_cast<double>(m.robots);
  double mu_max = 0.0;
  for (double v : m.entry) mu_max = std::max(mu_max, v);
  const double f_scale = n * (m.theta + mu_max) + 1e-300;  // individuals/s, the size of each term

  // Starting points in the feasible box 0 ≤ X_i ≤ min(S_i, N), keeping ΣX ≤ N.
  std::vector<Vec> starts;
  const auto push_if_feasible = [&](const Vec& x) {
    if (x.sum() <= n) starts.push_back(x);
  };
  Vec hi(k);
  for (int i = 0; i < k; ++i) hi[i] = std::min(m.capacity[static_cast<std::size_t>(i)], n);
  if (k <= 3) {
    int per = options.starts_per_axis;
    if (per == 0) per = k == 1 ? 64 : (k == 2 ? 24 : 12);
    std::vector<int> idx(static_cast<std::size_t>(k), 0);
    for (;;) {
      Vec x(k);
      // Interior grid (cell centres) so no start sits on the boundary where the entry term vanishes.
      for (int i = 0; i < k; ++i) x[i] = hi[i] * (idx[static_cast<std::size_t>(i)] + 0.5) / per;
      push_if_feasible(x);
      int d = 0;
      while (d < k && ++idx[static_cast<std::size_t>(d)] == per) idx[static_cast<std::size_t>(d++)] = 0;
      if (d == k) break;
    }
  } else {
    Rng rng(derive_seed(options.seed, {stream_id(Stream::model), 0x4650}));  // "FP"
    for (int s = 0; s < options.random_starts; ++s) {
      // Uniform on the simplex-clipped box: draw u_i, scale so the sum fits.
      Vec x(k);
      for (int i = 0; i < k; ++i) x[i] = hi[i] * rng.uniform();
      const double budget = n * rng.uniform();
      if (x.sum() > budget && x.sum() > 0.0) x *= budget / x.sum();
      push_if_feasible(x);
    }
  }

  std::vector<FixedPoint> found;
  for (Vec x : starts) {
    if (!newton(m, x, options.max_iterations, f_scale)) continue;
    bool duplicate = false;
    for (const FixedPoint& p : found) {
      double d = 0.0;
      for (int i = 0; i < k; ++i) d = std::max(d, std::fabs(p.x[static_cast<std::size_t>(i)] - x[i]));
      if (d <= options.merge_distance * n) {
        duplicate = true;
        break;
      }
    }
    if (duplicate) continue;
    FixedPoint p;
    p.x.assign(x.data(), x.data() + k);
    p.outside = std::max(0.0, n - x.sum());
    p.residual = residual(m, x).cwiseAbs().maxCoeff();
    p.eigenvalues = jacobian_eigenvalues(m, p.x);
    const double lead = p.eigenvalues.front().real();
    const double tol = 1e-9 * (m.theta + mu_max * (1.0 + n));
    p.stability = lead < -tol ? Stability::stable : (lead > tol ? Stability::unstable : Stability::marginal);
    found.push_back(std::move(p));
  }
  std::sort(found.begin(), found.end(), [](const FixedPoint& a, const FixedPoint& b) { return a.x < b.x; });
  return found;
}

}  // namespace swarmtune::sim::model
