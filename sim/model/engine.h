#pragma once
// The mean-field models as sim::Engine: a robot Scenario in, an occupancy trace out, so fitness,
// evolve, landscape and compare run on them unchanged (`--engine model` / `--engine ssa`).
//
// What the engine reads from the Scenario: robots (N), duration, sample_period, the resources'
// radius / target / appears_at, controller.theta / rho / decision_period. Capacities and entry
// rates follow ModelConfig's laws with the target resource (the first one if none is flagged) as
// the capacity resource: S = N there, S_i ∝ area, μ_i ∝ perimeter by default.
//
// θ: the robot controller's θ is a probability per decision (every decision_period T_d s), the
// model's is a rate in s⁻¹. The default mapping, mean_residence, uses θ_rate = θ / T_d with ρ
// unchanged: a robot that leaves with probability Q(D) per decision stays T_d / Q(D) s on average
// (a geometric number of decisions), and a rate Q(D)/T_d gives the same mean stay, for every D —
// equation 1's shape is kept exactly. The alternative, hazard, keeps the chance of leaving within
// one period for a lone robot: θ_rate = −ln(1 − θ)/T_d (θ clipped to 1 − 1e-6, so θ = 1 maps to
// 0.46 s⁻¹ at T_d = 30 s); ρ is again unchanged. fixed ignores the scenario's θ and ρ and uses
// EngineOptions::theta / rho (already rates).

#include <cstdint>

#include "sim/engine.h"
#include "sim/model/model.h"
#include "sim/model/ode.h"
#include "sim/scenario.h"

namespace swarmtune::sim::model {

enum class ThetaMapping { mean_residence, hazard, fixed };
const char* to_string(ThetaMapping mapping);
// "mean_residence" | "hazard" | "fixed"; throws naming `field` otherwise.
ThetaMapping parse_theta_mapping(const std::string& text, const std::string& field);

struct EngineOptions {
  ThetaMapping theta_mapping = ThetaMapping::mean_residence;
  double theta = 0.01;  // s⁻¹, ThetaMapping::fixed only
  double rho = 1667.0;  // ThetaMapping::fixed only
  double mu = 0.001;    // s⁻¹, entry rate of the capacity resource (Amé et al.)
  EntryLaw entry = EntryLaw::perimeter;
  CapacityRule capacity = CapacityRule::relative;
  double packing_fraction = 0.5;  // φ, CapacityRule::packing only (body radius from the scenario)
  OdeOptions ode;
};

void validate(const EngineOptions& options);

// The model a scenario stands for under `options` (validated; throws naming scenario fields).
ModelConfig model_config(const Scenario& scenario, const EngineOptions& options);

// Deterministic: the seed is ignored, the trace holds expected counts.
Engine ode_engine(const EngineOptions& options = {});
// Gillespie: stream derive_seed(seed, {Stream::model}).
Engine ssa_engine(const EngineOptions& options = {});

}  // namespace swarmtune::sim::model
