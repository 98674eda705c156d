#include "sim/model/ode.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <stdexcept>

#include <fmt/format.h>

namespace swarmtune::sim::model {
namespace {

// Dormand–Prince 5(4) tableau. Rows a_i, weights b (5th order, also the last stage: FSAL) and
// e = b − b̂ (the embedded 4th-order solution), so the error estimate is h Σ e_j k_j.
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176, a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
// Dense output (Hairer's DOPRI5 `contd5`, a 4th-order continuous extension). With Δ = y1 − y0,
// b = h k1 − Δ, c = Δ − h k7 − b and r = h Σ dn_j k_j, at t0 + s h (0 ≤ s ≤ 1):
//   y(s) = y0 + s (Δ + (1 − s)(b + s (c + (1 − s) r)))
// It samples the trace between natural steps instead of forcing a step onto every sample time
// (about 180 steps instead of 3600 for an hour sampled every second).
constexpr double dn1 = -12715105075.0 / 11282082432, dn3 = 87487479700.0 / 32700410799,
                 dn4 = -10690763975.0 / 1880347072, dn5 = 701980252875.0 / 199316789632,
                 dn6 = -1453857185.0 / 822651844, dn7 = 69997945.0 / 29380423;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200, e6 = 22.0 / 525,
                 e7 = -1.0 / 40;

// Right-hand side with a fixed set of present resources (constant over one segment between
// appearance times, so the stages never straddle a discontinuity).
void rhs(const Model& m, const std::vector<char>& present, const std::vector<double>& x, std::vector<double>& f) {
  const std::size_t k = x.size();
  double total = 0.0;
  for (double v : x) total += v;
  const double outside = static_cast<double>(m.robots) - total;
  for (std::size_t i = 0; i < k; ++i) {
    if (!present[i]) {
      f[i] = 0.0;
      continue;
    }
    f[i] = -x[i] * leave_rate(m, static_cast<int>(i), x[i]) + m.entry[i] * (1.0 - x[i] / m.capacity[i]) * outside;
  }
}

// X_i ≥ 0, X_i = 0 for absent resources, ΣX ≤ N.
void project(const Model& m, const std::vector<char>& present, std::vector<double>& x) {
  double total = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!present[i] || x[i] < 0.0) x[i] = 0.0;
    total += x[i];
  }
  const double n = static_cast<double>(m.robots);
  if (total > n)
    for (double& v : x) v *= n / total;
}

struct Integrator {
  const Model& m;
  const OdeOptions& opt;
  OdeStats stats;
  double h = 0.0;  // s, the step the controller would take next
  std::vector<double> k1, k2, k3, k4, k5, k6, k7, y, err, dense;
  // Optional sampling: every time in *times within a step is interpolated and handed to sample().
  const std::vector<double>* times = nullptr;
  std::size_t next = 0;
  std::function<void(const std::vector<char>&, std::vector<double>&)> sample;

  Integrator(const Model& model, const OdeOptions& options) : m(model), opt(options) {
    const std::size_t k = static_cast<std::size_t>(model.resources());
    for (auto* v : {&k1, &k2, &k3, &k4, &k5, &k6, &k7, &y, &err, &dense}) v->assign(k, 0.0);
  }

  double scale(double a, double b) const { return opt.atol + opt.rtol * std::max(std::fabs(a), std::fabs(b)); }

  // Hairer's starting step: h0 = 0.01 ‖x‖/‖f‖, or 1e-6 s when either is tiny, then one explicit
  // Euler probe to bound it by the second derivative.
  double initial_step(const std::vector<char>& present, const std::vector<double>& x, double span) {
    rhs(m, present, x, k1);
    ++stats.evaluations;
    double d0 = 0.0, d1 = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double sc = scale(x[i], x[i]);
      d0 += (x[i] / sc) * (x[i] / sc);
      d1 += (k1[i] / sc) * (k1[i] / sc);
    }
    d0 = std::sqrt(d0 / static_cast<double>(x.size()));
    d1 = std::sqrt(d1 / static_cast<double>(x.size()));
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = std::min(h0, span);
    for (std::size_t i = 0; i < x.size(); ++i) y[i] = x[i] + h0 * k1[i];
    rhs(m, present, y, k2);
    ++stats.evaluations;
    double d2 = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double sc = scale(x[i], x[i]);
      d2 += ((k2[i] - k1[i]) / sc) * ((k2[i] - k1[i]) / sc);
    }
    d2 = std::sqrt(d2 / static_cast<double>(x.size())) / h0;
    const double big = std::max(d1, d2);
    const double h1 = big <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / big, 1.0 / 5.0);
    return std::min({100.0 * h0, h1, span});
  }

  // Samples in (t0, t1] of the step just accepted (x = y(t0), y = y(t1), k1 = f(t0), k7 = f(t1)).
  void emit_samples(const std::vector<char>& present, const std::vector<double>& x, double t0, double t1, double step) {
    const std::size_t k = x.size();
    while (next < times->size() && (*times)[next] <= t1) {
      const double ts = (*times)[next++];
      if (ts >= t1) {
        dense = y;
      } else {
        const double s = (ts - t0) / step, s1 = 1.0 - s;
        for (std::size_t i = 0; i < k; ++i) {
          const double delta = y[i] - x[i];
          const double b = step * k1[i] - delta;
          const double c = delta - step * k7[i] - b;
          const double r5 = step * (dn1 * k1[i] + dn3 * k3[i] + dn4 * k4[i] + dn5 * k5[i] + dn6 * k6[i] + dn7 * k7[i]);
          dense[i] = x[i] + s * (delta + s1 * (b + s * (c + s1 * r5)));
        }
      }
      project(m, present, dense);
      sample(present, dense);
    }
  }

  // Advances x from t to t_end with the present-set fixed.
  void segment(const std::vector<char>& present, std::vector<double>& x, double t, double t_end) {
    if (!(t_end > t)) return;
    if (h <= 0.0) h = initial_step(present, x, t_end - t);
    rhs(m, present, x, k1);
    ++stats.evaluations;
    const std::size_t k = x.size();
    while (t < t_end) {
      if (stats.accepted + stats.rejected >= opt.max_steps)
        throw std::runtime_error(fmt::format(
            "model ODE: max_steps = {} reached at t = {} s before t = {} s (raise max_steps or loosen rtol/atol)",
            opt.max_steps, t, t_end));
      double step = h;
      if (opt.max_step > 0.0) step = std::min(step, opt.max_step);
      bool last = false;
      if (t + 1.01 * step >= t_end) {  // land exactly on t_end, no sliver step
        step = t_end - t;
        last = true;
      }
      for (std::size_t i = 0; i < k; ++i) y[i] = x[i] + step * a21 * k1[i];
      rhs(m, present, y, k2);
      for (std::size_t i = 0; i < k; ++i) y[i] = x[i] + step * (a31 * k1[i] + a32 * k2[i]);
      rhs(m, present, y, k3);
      for (std::size_t i = 0; i < k; ++i) y[i] = x[i] + step * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
      rhs(m, present, y, k4);
      for (std::size_t i = 0; i < k; ++i) y[i] = x[i] + step * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
      rhs(m, present, y, k5);
      for (std::size_t i = 0; i < k; ++i)
        y[i] = x[i] + step * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
      rhs(m, present, y, k6);
      for (std::size_t i = 0; i < k; ++i)
        y[i] = x[i] + step * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
      rhs(m, present, y, k7);
      stats.evaluations += 6;
      double norm = 0.0;
      for (std::size_t i = 0; i < k; ++i) {
        const double e = step * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
        const double r = e / scale(x[i], y[i]);
        norm += r * r;
      }
      norm = std::sqrt(norm / static_cast<double>(k));
      // Step-size controller: h ← h · clamp(0.9 · err^(−1/5), 0.2, 5).
      const double factor = norm == 0.0 ? 5.0 : std::clamp(0.9 * std::pow(norm, -0.2), 0.2, 5.0);
      if (norm <= 1.0) {
        ++stats.accepted;
        const double t_old = t;
        t = last ? t_end : t + step;
        if (times) emit_samples(present, x, t_old, t, step);
        x = y;
        project(m, present, x);
        // FSAL: k7 is f(y); after a projection that moved y, recompute.
        if (x == y) k1 = k7;
        else {
          rhs(m, present, x, k1);
          ++stats.evaluations;
        }
        if (!last || factor < 1.0) h = step * factor;  // a clipped last step does not shrink h
      } else {
        if (!std::isfinite(norm))
          throw std::runtime_error(fmt::format("model ODE: non-finite error estimate at t = {} s", t));
        ++stats.rejected;
        h = step * std::min(1.0, factor);
      }
    }
  }
};

std::vector<char> present_at(const Model& m, double t) {
  std::vector<char> present(static_cast<std::size_t>(m.resources()));
  for (std::size_t i = 0; i < present.size(); ++i) present[i] = t >= m.appears_at[i] ? 1 : 0;
  return present;
}

// Advances x over [t0, t1], splitting at appearance times.
void advance(Integrator& in, std::vector<double>& x, double t0, double t1) {
  const Model& m = in.m;
  double t = t0;
  while (t < t1) {
    double next = t1;
    for (double a : m.appears_at)
      if (a > t && a < next) next = a;
    in.segment(present_at(m, t), x, t, next);
    t = next;
  }
}

}  // namespace

void validate(const OdeOptions& o) {
  const auto bad = [](const char* field, double v, const char* allowed) {
    throw std::invalid_argument(fmt::format("{} = {}: {}", field, v, allowed));
  };
  if (!std::isfinite(o.rtol) || !(o.rtol > 0.0) || o.rtol >= 1.0) bad("rtol", o.rtol, "must be in (0, 1)");
  if (!std::isfinite(o.atol) || !(o.atol > 0.0)) bad("atol", o.atol, "must be a finite number > 0");
  if (!std::isfinite(o.max_step) || o.max_step < 0.0) bad("max_step", o.max_step, "must be >= 0 s (0 = no limit)");
  if (o.max_steps < 1) bad("max_steps", static_cast<double>(o.max_steps), "must be >= 1");
}

std::vector<double> sample_times(double duration, double sample_period) {
  if (!std::isfinite(duration) || duration < 0.0)
    throw std::invalid_argument(fmt::format("duration = {}: must be a finite number >= 0 (s)", duration));
  if (!std::isfinite(sample_period) || !(sample_period > 0.0))
    throw std::invalid_argument(fmt::format("sample_period = {}: must be a finite number > 0 (s)", sample_period));
  // A period past the end would leave the t = 0 sample alone (a run of length 0 needs no period).
  if (duration > 0.0 && sample_period > duration)
    throw std::invalid_argument(fmt::format("sample_period = {}: must be <= duration ({} s)", sample_period, duration));
  const double count = std::floor(duration / sample_period * (1.0 + 1e-12) + 1e-9);
  if (count > 1e8)
    throw std::invalid_argument(
        fmt::format("sample_period = {}: gives {} samples over duration = {} s; at most 1e8 allowed", sample_period,
                    count, duration));
  std::vector<double> times(static_cast<std::size_t>(count) + 1);
  for (std::size_t j = 0; j < times.size(); ++j) times[j] = static_cast<double>(j) * sample_period;
  return times;
}

std::vector<double> integrate_to(const Model& model, std::vector<double> x0, double t0, double t1,
                                 const OdeOptions& options, OdeStats* stats) {
  validate(options);
  if (x0.size() != static_cast<std::size_t>(model.resources()))
    throw std::invalid_argument(
        fmt::format("x0: {} values, must give one count per resource ({})", x0.size(), model.resources()));
  Integrator in(model, options);
  project(model, present_at(model, t0), x0);
  advance(in, x0, t0, t1);
  if (stats) *stats = in.stats;
  return x0;
}

OccupancyTrace integrate_trace(const Model& model, double duration, double sample_period, int target,
                               const OdeOptions& options, std::span<const double> x0, OdeStats* stats) {
  validate(model);
  validate(options);
  const std::size_t k = static_cast<std::size_t>(model.resources());
  if (!x0.empty() && x0.size() != k)
    throw std::invalid_argument(fmt::format("x0: {} values, must give one count per resource ({})", x0.size(), k));
  OccupancyTrace trace;
  trace.robots = model.robots;
  trace.resources = model.resources();
  trace.target = target;
  trace.duration = duration;
  trace.appears_at = model.appears_at;
  trace.times = sample_times(duration, sample_period);
  trace.counts.reserve(trace.times.size() * (k + 1));

  std::vector<double> x = x0.empty() ? std::vector<double>(k, 0.0) : std::vector<double>(x0.begin(), x0.end());
  Integrator in(model, options);
  project(model, present_at(model, 0.0), x);
  const double n = static_cast<double>(model.robots);
  const auto record = [&](const std::vector<char>&, const std::vector<double>& v) {
    double total = 0.0;
    for (double c : v) total += c;
    trace.counts.push_back(std::max(0.0, n - total));
    trace.counts.insert(trace.counts.end(), v.begin(), v.end());
  };
  record({}, x);  // t = 0
  in.times = &trace.times;
  in.next = 1;
  in.sample = record;
  advance(in, x, 0.0, trace.times.back());
  if (stats) *stats = in.stats;
  return trace;
}

}  // namespace swarmtune::sim::model
