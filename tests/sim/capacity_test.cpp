// sim::measure_capacity: a resource's capacity emerges from bodies, the 10 cm avoidance range and
// the controller (docs/simulator.md), with no cap anywhere in the code. Fixed seeds; the tolerances are
// stated with each check.

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/capacity.h"
#include "sim/scenario.h"

namespace swarmtune::sim {
namespace {

TEST(Capacity, ASmallResourceCannotHostTheGroupAndALargeOneCan) {
  Scenario sc = figure4a_scenario();
  sc.duration = 1800.0;
  CapacityOptions o;
  o.radii = {0.15, 0.25, 0.45};
  o.runs = 3;
  o.seed = 5;
  const std::vector<CapacityRow> rows = measure_capacity(sc, o);
  ASSERT_EQ(rows.size(), 3u);
  // Ten 3.5 cm robots cover 20 % of a 0.15 m disc, so bodies alone would let all of them on;
  // what keeps newcomers off is the crowd they detect at 10 cm (measured: 4 of 10 at 30 min).
  EXPECT_LE(rows[0].filled, 6.0) << "0.15 m holds " << rows[0].filled;
  EXPECT_GE(rows[2].filled, 9.5) << "0.45 m holds " << rows[2].filled << " of 10";
  EXPECT_LT(rows[0].filled, rows[1].filled);
  EXPECT_LE(rows[1].filled, rows[2].filled);
  for (const CapacityRow& r : rows) {
    EXPECT_EQ(r.robots, 10);
    EXPECT_GE(r.filled_min, 0);
    EXPECT_LE(r.filled_min, r.filled_max);
    EXPECT_LE(r.filled_max, 10);
    // Released on it, the group stays (nobody leaves at θ = 0 and BackToResource turns robots
    // back in); only as many as random placement can put there start on it.
    EXPECT_LE(r.placed, 10);
    EXPECT_GE(r.kept + 1e-9, std::min(r.filled, static_cast<double>(r.placed))) << "radius " << r.radius;
  }
  // Equation 2's S: N for the target (0.25 m), N·(r/0.25)² otherwise.
  EXPECT_DOUBLE_EQ(rows[1].model_s, 10.0);
  EXPECT_NEAR(rows[2].model_s, 10.0 * 3.24, 1e-9);
  // Crowded robots meet more: D of the full small resource above that of the sparse large one.
  EXPECT_GT(rows[0].mean_density, rows[2].mean_density);
}

TEST(Capacity, TheSameSeedGivesTheSameTable) {
  Scenario sc = figure4a_scenario();
  sc.duration = 300.0;
  CapacityOptions o;
  o.radii = {0.2, 0.3};
  o.runs = 2;
  const std::string a = capacity_to_csv(measure_capacity(sc, o));
  const std::string b = capacity_to_csv(measure_capacity(sc, o));
  EXPECT_EQ(a, b);
  // Adding a radius leaves the others' runs alone (seeds are keyed by the radius).
  o.radii = {0.3};
  const std::string c = capacity_to_csv(measure_capacity(sc, o));
  EXPECT_NE(a.find(c.substr(c.find('\n') + 1)), std::string::npos) << a << "\n" << c;
  EXPECT_EQ(a.substr(0, a.find('\n')),
            "radius,robots,runs,filled,filled_sd,filled_min,filled_max,placed,kept,mean_events,mean_D,model_S");
}

TEST(Capacity, ARadiusThatDoesNotFitIsRejectedNamingIt) {
  Scenario sc = figure4a_scenario();
  CapacityOptions o;
  o.radii = {1.5};
  try {
    measure_capacity(sc, o);
    FAIL() << "accepted a 1.5 m resource in a 1 m arena";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("radius 1.5 m"), std::string::npos) << e.what();
  }
  o.radii = {0.2};
  o.runs = 0;
  EXPECT_THROW(measure_capacity(sc, o), std::invalid_argument);
}

TEST(Capacity, ATableReadsBackAsACurveInterpolatedBetweenRadii) {
  std::vector<CapacityRow> rows(2);
  rows[0].radius = 0.2;
  rows[0].filled = 6.0;
  rows[1].radius = 0.3;
  rows[1].filled = 10.0;
  const auto curve = parse_capacity_csv(capacity_to_csv(rows), "cap.csv");
  ASSERT_EQ(curve.size(), 2u);
  EXPECT_DOUBLE_EQ(capacity_at(curve, 0.2, "cap.csv"), 6.0);
  EXPECT_DOUBLE_EQ(capacity_at(curve, 0.25, "cap.csv"), 8.0);
  EXPECT_DOUBLE_EQ(capacity_at(curve, 0.3, "cap.csv"), 10.0);
  try {
    capacity_at(curve, 0.45, "cap.csv");
    FAIL() << "extrapolated";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cap.csv: radius 0.45 m is outside the measured radii [0.2, 0.3] m"),
              std::string::npos)
        << e.what();
  }
}

TEST(Capacity, AMalformedTableIsRejectedNamingTheLineAndField) {
  const auto message = [](const std::string& text) {
    try {
      parse_capacity_csv(text, "cap.csv");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("").find("cap.csv: empty"), std::string::npos);
  EXPECT_NE(message("radius,kept\n0.2,3\n").find("no column 'filled'"), std::string::npos);
  EXPECT_NE(message("radius,filled\n").find("no rows"), std::string::npos);
  EXPECT_NE(message("radius,filled\n0.2,nan\n").find("line 2: filled = 'nan'"), std::string::npos);
  EXPECT_NE(message("radius,filled\n0.2,3x\n").find("line 2: filled = '3x'"), std::string::npos);
  EXPECT_NE(message("radius,filled\n0.2\n").find("line 2: 1 fields, the header has 2"), std::string::npos);
  EXPECT_NE(message("radius,filled\n0.2,3\n0.2,4\n").find("radius 0.2 appears twice"), std::string::npos);
  EXPECT_NE(message("radius,filled\n0,3\n").find("radius = 0: must be > 0"), std::string::npos);
}

}  // namespace
}  // namespace swarmtune::sim
