#include "sim/model/engine.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "sim/model/ssa.h"
#include "sim/rng.h"

namespace swarmtune::sim::model {
namespace {

[[noreturn]] void fail(const std::string& field, double value, const std::string& allowed) {
  throw std::invalid_argument(fmt::format("{} = {}: {}", field, value, allowed));
}

// Largest per-decision θ the hazard mapping takes (−ln(1e-6) ≈ 13.8 decisions' worth of hazard).
constexpr double kHazardThetaCap = 1.0 - 1e-6;

}  // namespace

const char* to_string(ThetaMapping mapping) {
  switch (mapping) {
    case ThetaMapping::mean_residence: return "mean_residence";
    case ThetaMapping::hazard: return "hazard";
    case ThetaMapping::fixed: return "fixed";
  }
  return "?";
}

ThetaMapping parse_theta_mapping(const std::string& text, const std::string& field) {
  if (text == "mean_residence") return ThetaMapping::mean_residence;
  if (text == "hazard") return ThetaMapping::hazard;
  if (text == "fixed") return ThetaMapping::fixed;
  throw std::invalid_argument(fmt::format("{} = \"{}\": must be one of mean_residence, hazard, fixed", field, text));
}

void validate(const EngineOptions& o) {
  if (!std::isfinite(o.theta) || o.theta < 0.0) fail("model.theta", o.theta, "must be a finite rate >= 0 (s^-1)");
  if (!std::isfinite(o.rho) || o.rho < 0.0) fail("model.rho", o.rho, "must be a finite number >= 0");
  if (!std::isfinite(o.mu) || !(o.mu > 0.0)) fail("model.mu", o.mu, "must be a finite rate > 0 (s^-1)");
  if (o.capacity == CapacityRule::packing &&
      (!std::isfinite(o.packing_fraction) || !(o.packing_fraction > 0.0) || o.packing_fraction > 1.0))
    fail("model.packing_fraction", o.packing_fraction, "must be in (0, 1]");
  validate(o.ode);
}

ModelConfig model_config(const Scenario& s, const EngineOptions& o) {
  validate(o);
  if (s.resources.empty())
    throw std::invalid_argument("scenario.resources = []: the model needs at least one resource");
  const ControllerParams& c = s.controller;
  if (!std::isfinite(c.decision_period) || !(c.decision_period > 0.0))
    fail("scenario.controller.decision_period", c.decision_period, "must be a finite number > 0 (s)");
  if (o.theta_mapping != ThetaMapping::fixed) {
    if (!std::isfinite(c.theta) || c.theta < 0.0 || c.theta > 1.0)
      fail("scenario.controller.theta", c.theta, "must be a probability per decision in [0, 1]");
    if (!std::isfinite(c.rho) || c.rho < 0.0) fail("scenario.controller.rho", c.rho, "must be a finite number >= 0");
  }
  ModelConfig m;
  m.robots = s.robots;
  for (const Resource& r : s.resources) {
    m.radii.push_back(r.radius);
    m.appears_at.push_back(r.appears_at);
  }
  const int target = s.target_index();
  m.capacity_index = target >= 0 ? target : 0;
  switch (o.theta_mapping) {
    case ThetaMapping::mean_residence:
      m.theta = c.theta / c.decision_period;
      m.rho = c.rho;
      break;
    case ThetaMapping::hazard:
      m.theta = -std::log1p(-std::min(c.theta, kHazardThetaCap)) / c.decision_period;
      m.rho = c.rho;
      break;
    case ThetaMapping::fixed:
      m.theta = o.theta;
      m.rho = o.rho;
      break;
  }
  m.mu = o.mu;
  m.entry = o.entry;
  m.capacity = o.capacity;
  m.packing_fraction = o.packing_fraction;
  m.body_radius = s.robot.body_radius;
  try {
    validate(m);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("scenario (model engine): {}", e.what()));
  }
  return m;
}

Engine ode_engine(const EngineOptions& options) {
  validate(options);
  return [options](const Scenario& scenario, std::uint64_t /*seed*/) {
    const Model m = make_model(model_config(scenario, options));
    return integrate_trace(m, scenario.duration, scenario.sample_period, scenario.target_index(), options.ode);
  };
}

Engine ssa_engine(const EngineOptions& options) {
  validate(options);
  return [options](const Scenario& scenario, std::uint64_t seed) {
    const Model m = make_model(model_config(scenario, options));
    Rng rng(derive_seed(seed, {stream_id(Stream::model)}));
    return simulate_ssa(m, scenario.duration, scenario.sample_period, scenario.target_index(), rng);
  };
}

}  // namespace swarmtune::sim::model
