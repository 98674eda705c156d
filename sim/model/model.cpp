#include "sim/model/model.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace swarmtune::sim::model {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& allowed) {
  throw std::invalid_argument(fmt::format("{} = {}: {}", field, value, allowed));
}

std::string num(double v) { return fmt::format("{}", v); }

void require_positive(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, num(v), "must be a finite number > 0");
  if (!(v > 0.0)) fail(field, num(v), "must be > 0");
}
void require_non_negative(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, num(v), "must be a finite number >= 0");
  if (v < 0.0) fail(field, num(v), "must be >= 0");
}

}  // namespace

const char* to_string(EntryLaw law) {
  switch (law) {
    case EntryLaw::perimeter: return "perimeter";
    case EntryLaw::area: return "area";
    case EntryLaw::constant: return "constant";
  }
  return "?";
}

const char* to_string(CapacityRule rule) { return rule == CapacityRule::relative ? "relative" : "packing"; }

EntryLaw parse_entry_law(const std::string& text, const std::string& field) {
  if (text == "perimeter") return EntryLaw::perimeter;
  if (text == "area") return EntryLaw::area;
  if (text == "constant") return EntryLaw::constant;
  fail(field, fmt::format("\"{}\"", text), "must be one of perimeter, area, constant");
}

CapacityRule parse_capacity_rule(const std::string& text, const std::string& field) {
  if (text == "relative") return CapacityRule::relative;
  if (text == "packing") return CapacityRule::packing;
  fail(field, fmt::format("\"{}\"", text), "must be one of relative, packing");
}

void validate(const ModelConfig& c) {
  if (c.robots < 1) fail("robots", std::to_string(c.robots), "must be an integer >= 1");
  if (c.radii.empty()) fail("radii", "[]", "must list at least one resource radius (m)");
  for (std::size_t i = 0; i < c.radii.size(); ++i) require_positive(fmt::format("radii[{}]", i), c.radii[i]);
  const int k = static_cast<int>(c.radii.size());
  if (c.capacity_index < 0 || c.capacity_index >= k)
    fail("capacity_index", std::to_string(c.capacity_index),
         fmt::format("must name a resource, 0..{} (0-based)", k - 1));
  require_non_negative("theta", c.theta);
  require_non_negative("rho", c.rho);
  require_positive("mu", c.mu);
  if (c.capacity == CapacityRule::packing) {
    require_positive("packing_fraction", c.packing_fraction);
    if (c.packing_fraction > 1.0) fail("packing_fraction", num(c.packing_fraction), "must be in (0, 1]");
    require_positive("body_radius", c.body_radius);
  }
  if (!c.appears_at.empty() && c.appears_at.size() != c.radii.size())
    fail("appears_at", fmt::format("{} values", c.appears_at.size()),
         fmt::format("must be empty or give one time per resource ({})", c.radii.size()));
  for (std::size_t i = 0; i < c.appears_at.size(); ++i)
    require_non_negative(fmt::format("appears_at[{}]", i), c.appears_at[i]);
}

void validate(const Model& m) {
  if (m.robots < 1) fail("robots", std::to_string(m.robots), "must be an integer >= 1");
  if (m.capacity.empty()) fail("capacity", "[]", "must list at least one resource");
  require_non_negative("theta", m.theta);
  require_non_negative("rho", m.rho);
  if (m.entry.size() != m.capacity.size())
    fail("entry", fmt::format("{} values", m.entry.size()),
         fmt::format("must give one rate per resource ({})", m.capacity.size()));
  if (m.appears_at.size() != m.capacity.size())
    fail("appears_at", fmt::format("{} values", m.appears_at.size()),
         fmt::format("must give one time per resource ({})", m.capacity.size()));
  for (std::size_t i = 0; i < m.capacity.size(); ++i) {
    require_positive(fmt::format("capacity[{}]", i), m.capacity[i]);
    require_non_negative(fmt::format("entry[{}]", i), m.entry[i]);
    require_non_negative(fmt::format("appears_at[{}]", i), m.appears_at[i]);
  }
}

Model make_model(const ModelConfig& c) {
  validate(c);
  Model m;
  m.robots = c.robots;
  m.theta = c.theta;
  m.rho = c.rho;
  const double rc = c.radii[static_cast<std::size_t>(c.capacity_index)];
  const double n = static_cast<double>(c.robots);
  for (double r : c.radii) {
    const double ratio = r / rc;
    m.capacity.push_back(c.capacity == CapacityRule::relative
                             ? n * ratio * ratio
                             : c.packing_fraction * (r / c.body_radius) * (r / c.body_radius));
    switch (c.entry) {
      case EntryLaw::perimeter: m.entry.push_back(c.mu * ratio); break;
      case EntryLaw::area: m.entry.push_back(c.mu * ratio * ratio); break;
      case EntryLaw::constant: m.entry.push_back(c.mu); break;
    }
  }
  m.appears_at = c.appears_at.empty() ? std::vector<double>(c.radii.size(), 0.0) : c.appears_at;
  validate(m);
  return m;
}

void derivative(const Model& m, double t, const double* x, double* dxdt) {
  const int k = m.resources();
  double total = 0.0;
  for (int i = 0; i < k; ++i) total += x[i];
  const double outside = static_cast<double>(m.robots) - total;
  for (int i = 0; i < k; ++i) {
    const auto s = static_cast<std::size_t>(i);
    if (t < m.appears_at[s]) {
      dxdt[i] = 0.0;
      continue;
    }
    dxdt[i] = -x[i] * leave_rate(m, i, x[i]) + m.entry[s] * (1.0 - x[i] / m.capacity[s]) * outside;
  }
}

void jacobian(const Model& m, const double* x, double* jac) {
  const int k = m.resources();
  double total = 0.0;
  for (int i = 0; i < k; ++i) total += x[i];
  const double outside = static_cast<double>(m.robots) - total;
  for (int i = 0; i < k; ++i) {
    const auto s = static_cast<std::size_t>(i);
    const double u = x[i] / m.capacity[s];
    const double g = 1.0 + m.rho * u * u;
    const double cross = -m.entry[s] * (1.0 - u);
    for (int j = 0; j < k; ++j) jac[i * k + j] = cross;
    // d(x Q(x))/dx = θ (1 − ρu²)/(1 + ρu²)²
    jac[i * k + i] = -m.theta * (1.0 - m.rho * u * u) / (g * g) - m.entry[s] * outside / m.capacity[s] + cross;
  }
}

}  // namespace swarmtune::sim::model
