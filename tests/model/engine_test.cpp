// The model engines behind sim::Engine: what they read from a Scenario, the θ mapping, the
// determinism that the parallel evaluator relies on, and bad fields named.

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sim/model/engine.h"
#include "sim/model/model.h"
#include "tests/support/messages.h"

namespace swarmtune::sim::model {
namespace {

using swarmtune::test::message_of;

Scenario two_resource_scenario() {
  Scenario s;
  s.robots = 10;
  s.duration = 3600.0;
  s.sample_period = 1.0;
  Resource target;
  target.radius = 0.25;
  target.target = true;
  Resource large;
  large.radius = 0.45;
  s.resources = {large, target};  // target second: the capacity resource follows the flag
  s.controller.theta = 1.0;
  s.controller.rho = 600.0;
  s.controller.decision_period = 30.0;
  return s;
}

TEST(ModelEngine, ReadsTheScenarioWithTheTargetAsCapacityResource) {
  const ModelConfig c = model_config(two_resource_scenario(), {});
  EXPECT_EQ(c.robots, 10);
  EXPECT_EQ(c.radii, (std::vector<double>{0.45, 0.25}));
  EXPECT_EQ(c.capacity_index, 1);
  const Model m = make_model(c);
  EXPECT_DOUBLE_EQ(m.capacity[1], 10.0);
  EXPECT_NEAR(m.capacity[0], 10.0 * 0.45 * 0.45 / 0.0625, 1e-12);
}

TEST(ModelEngine, FirstResourceIsTheCapacityResourceWhenNoneIsFlagged) {
  Scenario s = two_resource_scenario();
  for (Resource& r : s.resources) r.target = false;
  EXPECT_EQ(model_config(s, {}).capacity_index, 0);
}

TEST(ModelEngine, MeanResidenceMappingDividesThetaByTheDecisionPeriod) {
  EngineOptions o;
  const ModelConfig c = model_config(two_resource_scenario(), o);
  EXPECT_DOUBLE_EQ(c.theta, 1.0 / 30.0);  // a lone robot stays 30 s on average, as with Q = 1
  EXPECT_DOUBLE_EQ(c.rho, 600.0);
  o.theta_mapping = ThetaMapping::hazard;
  Scenario s = two_resource_scenario();
  s.controller.theta = 0.5;
  EXPECT_DOUBLE_EQ(model_config(s, o).theta, std::log(2.0) / 30.0);  // P(leave within 30 s) = 0.5
  o.theta_mapping = ThetaMapping::fixed;
  o.theta = 0.02;
  o.rho = 50.0;
  EXPECT_DOUBLE_EQ(model_config(s, o).theta, 0.02);
  EXPECT_DOUBLE_EQ(model_config(s, o).rho, 50.0);
}

TEST(ModelEngine, OdeTraceHasExpectedCountsAndIgnoresTheSeed) {
  const Engine engine = ode_engine();
  const Scenario s = two_resource_scenario();
  const OccupancyTrace a = engine(s, 1), b = engine(s, 2);
  EXPECT_EQ(trace_to_csv(a), trace_to_csv(b));
  EXPECT_EQ(a.samples(), 3601u);
  EXPECT_EQ(a.target, 1);
  EXPECT_EQ(a.robots, 10);
}

TEST(ModelEngine, SsaEngineIsDeterministicWhenCalledConcurrently) {
  const Engine engine = ssa_engine();
  const Scenario s = two_resource_scenario();
  std::vector<std::string> serial;
  for (std::uint64_t seed = 0; seed < 8; ++seed) serial.push_back(trace_to_csv(engine(s, seed)));
  std::vector<std::string> parallel(8);
  std::vector<std::thread> threads;
  for (std::uint64_t seed = 0; seed < 8; ++seed)
    threads.emplace_back([&, seed] { parallel[seed] = trace_to_csv(engine(s, seed)); });
  for (auto& t : threads) t.join();
  EXPECT_EQ(serial, parallel);
  EXPECT_NE(serial[0], serial[1]);
}

TEST(ModelEngine, RejectsBadScenarioAndOptionFieldsWithMessages) {
  Scenario s = two_resource_scenario();
  s.controller.theta = 1.5;
  EXPECT_EQ(message_of([&] { model_config(s, {}); }),
            "scenario.controller.theta = 1.5: must be a probability per decision in [0, 1]");
  s = two_resource_scenario();
  s.controller.decision_period = 0.0;
  EXPECT_EQ(message_of([&] { model_config(s, {}); }),
            "scenario.controller.decision_period = 0: must be a finite number > 0 (s)");
  s = two_resource_scenario();
  s.resources.clear();
  EXPECT_EQ(message_of([&] { model_config(s, {}); }), "scenario.resources = []: the model needs at least one resource");
  s = two_resource_scenario();
  s.resources[0].radius = -1.0;
  EXPECT_EQ(message_of([&] { model_config(s, {}); }), "scenario (model engine): radii[0] = -1: must be > 0");
  EngineOptions o;
  o.mu = -0.5;
  EXPECT_EQ(message_of([&] { ode_engine(o); }), "model.mu = -0.5: must be a finite rate > 0 (s^-1)");
  EXPECT_EQ(message_of([] { parse_theta_mapping("log", "--theta-mapping"); }),
            "--theta-mapping = \"log\": must be one of mean_residence, hazard, fixed");
}

}  // namespace
}  // namespace swarmtune::sim::model
