#pragma once
// The robot simulator. `World` is fixed for one run (the scenario plus where its resources were
// placed, and everything derived from them); `Swarm` is the mutable state: the positions as arrays
// (the neighbour scans read them for every robot) and one RobotState record per robot for the rest.
// `step(world, swarm, rng)` advances every robot by one control step (MuJoCo's model/data split).

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "sim/engine.h"
#include "sim/rng.h"
#include "sim/scenario.h"
#include "sim/sensors.h"
#include "sim/trace.h"

namespace swarmtune::sim {

enum class State : std::uint8_t { explore = 0, stay = 1, back_to_resource = 2 };
// What the wheels are doing. forward: straight run; turn: random-walk turn on the spot;
// avoid: obstacle-avoidance turn on the spot; u_turn / spin: BackToResource's turns.
enum class Motion : std::uint8_t { forward = 0, turn = 1, avoid = 2, u_turn = 3, spin = 4 };

const char* to_string(State state);

struct PlacedResource {
  double x = 0.0, y = 0.0;  // m
  double radius = 0.0;      // m
  double appears_at = 0.0;  // s
  bool target = false;
};

struct World {
  Scenario scenario;
  std::vector<PlacedResource> resources;

  // Derived once (all times in control steps).
  double dt = 0.1;  // s
  long steps = 0;   // control steps in the run
  long steps_per_sample = 10;
  int decision_steps = 300;        // 30 s window
  int avoid_steps = 10;            // one avoidance manoeuvre
  int back_steps = 50;             // BackToResource timeout
  double speed = 0.1;              // m/s forward
  double spin_rate = 3.77;         // rad/s on the spot at cruise wheel speed: 2·v/wheel_base
  double e_max = 30.0;             // most collision events in one window
  double decision_seconds = 30.0;  // the window in s (decision_steps · dt), for Q per second
  // Collisions counted by proximity (controller.count_range > 0): the squared centre distance
  // below which another robot is in range, and how many robots can be in range at once.
  double count_reach2 = 0.0;
  int contact_slots = 0;
  double count_wall_reach = 0.0;  // m: centre radius beyond which the wall is in range
  // The avoidance turn: angle = π · (avoid_lo + avoid_span · u), u uniform in [0, 1).
  double avoid_lo = 0.5, avoid_span = 0.5;
  double arena_reach2 = 0.0;      // (R − r)²: squared distance the centre may reach
  double contact2 = 0.0;          // (2r)²
  double max_move = 0.0;          // m, the most a robot moves in one step (cruise speed · dt)
  double inv_ground_step = 0.0;   // 1 / the most the ground point moves in one step
  double inv_close_in = 0.0;      // 1 / (2·max_move): steps per metre two robots can close in
  double interaction = 0.0;       // m, centre distance below which another robot can matter
  double sweep_reach2 = 0.0;      // squared centre distance beyond which a move cannot touch a disc
  double noise_gain = 1.0;        // the most sensor noise can multiply a reading by
  double wall_watch2 = 0.0;       // squared centre radius beyond which the wall can be sensed
  bool use_grid = true;           // cell lists pay off only for larger swarms
  std::vector<long> appear_step;  // per resource, first step at which it exists

  // Uniform grid over the arena's bounding square (cell lists).
  int grid_n = 1;             // cells per side
  double cell = 1.0;          // m
  double grid_origin = -1.0;  // m
  // Neighbour lists on the cells (sim/neighbours.h): a robot's list holds everyone within
  // list_reach of it when built, and answers its gathers for list_steps steps after that.
  bool use_lists = false;
  int list_steps = 0;
  double list_reach = 0.0;  // m
  double list_reach2 = 0.0;
  int list_slots = 0;          // the most robots a list can hold (an area bound, as for contact_slots)
  bool count_by_list = false;  // the proximity count may read the lists (count range ≤ interaction)

  IrResponse ir;
  SensorGeometry geometry;

  World(const Scenario& scenario, std::vector<PlacedResource> placed);
};

// Places the scenario's resources (fixed ones where given, the others uniformly at random, fully
// inside the arena and `placement_gap` apart) and builds the World. Throws std::runtime_error if
// random placement fails.
World make_world(const Scenario& scenario, Rng& placement_rng);

// The control state of one robot: its heading, the motion under way and the controller's
// counters. One record per robot, so that the step reaches all of a robot's fields through one
// pointer (the positions, which the neighbour scans read for every robot, stay arrays of their own).
struct RobotState {
  double c = 1.0, s = 0.0;         // heading unit vector
  double rc = 1.0, rs = 0.0;       // per-step rotation of the current motion (cos, sin)
  std::int32_t motion_left = 1;    // steps left in the current motion (-1: open-ended)
  std::int32_t decision_left = 0;  // steps to the next leave decision (Stay)
  std::int32_t back_left = 0;      // steps before BackToResource gives up
  std::int32_t events = 0;         // collision events in the current window
  std::int32_t quiet = 0;          // steps during which nobody can be within reach
  std::int32_t ground_quiet = 0;   // steps during which the ground reading holds
  State state = State::explore;
  Motion motion = Motion::forward;
  std::int8_t ground = -1;   // last ground reading: resource index or -1
  std::int8_t home = -1;     // resource of Stay / BackToResource, -1 none
  std::int8_t leaving = -1;  // resource just left and ignored, -1 none
};

struct Swarm {
  // Hot state, one entry per robot.
  std::vector<double> x, y;  // m
  std::vector<RobotState> robot;
  // Proximity collisions only: who was in count range at the last count, contact_slots entries
  // per robot (robot indices; the robot count itself stands for the wall), and how many.
  std::vector<std::int32_t> contacts;
  std::vector<std::uint8_t> contact_count;
  std::vector<std::int32_t> count_quiet;  // steps during which nobody can come within count range

  // Cell lists (sim/neighbours.h): built on the first step, then kept up to date.
  std::vector<std::int32_t> cell_start, cell_cursor, cell_items, robot_cell;
  bool grid_ready = false;
  // Neighbour lists (world.use_lists): list_slots entries per robot, how many, and the step each
  // was built at (a list older than world.list_steps is built again before it is used).
  std::vector<std::int32_t> list, list_size;
  std::vector<long> list_built;
  static constexpr long kNeverBuilt = std::numeric_limits<long>::min() / 2;  // a list_built that is never fresh
  // Scratch for one robot's neighbourhood: positions, squared distances, indices.
  std::vector<double> nx, ny, nd2, scratch;
  std::vector<std::int32_t> kept;

  long step = 0;

  // Cold statistics, for calibrate and tests.
  long decisions = 0;
  long leaves = 0;
  double sum_events = 0.0;
  double sum_events2 = 0.0;
  double sum_density = 0.0;
  long robot_events = 0;
  long wall_events = 0;
};

// Robots at random non-overlapping positions (outside the resources unless the scenario says
// `anywhere`), random headings, all in Explore. Throws std::runtime_error if they cannot be placed.
Swarm make_swarm(const World& world, Rng& placement_rng, Rng& rng);
// `count` robots at random non-overlapping positions inside resource `resource`, all in Stay.
Swarm make_swarm_on_resource(const World& world, int resource, int count, Rng& placement_rng, Rng& rng);

void step(const World& world, Swarm& swarm, Rng& rng);

// Density estimate and leave probability of one decision (docs/simulator.md).
double density_estimate(const ControllerParams& params, double e_max, int events);
inline double leave_probability(double theta, double rho, double density) {
  return theta / (1.0 + rho * density * density);
}
// The probability that one decision leaves: Q itself (Q per decision), or 1 − exp(−T·Q) for a
// rate Q per second over the window T (controller.leave_unit).
inline double decision_leave_probability(LeaveUnit unit, double window_seconds, double theta, double rho,
                                         double density) {
  const double q = leave_probability(theta, rho, density);
  return unit == LeaveUnit::per_decision ? q : -std::expm1(-window_seconds * q);
}

// Which resource (index) contains point (px, py) at step `step`, -1 if none.
inline int resource_at(const World& world, double px, double py, long step) {
  const std::size_t k_count = world.resources.size();
  const PlacedResource* res = world.resources.data();
  for (std::size_t k = 0; k < k_count; ++k) {
    const double dx = px - res[k].x, dy = py - res[k].y;
    if (dx * dx + dy * dy <= res[k].radius * res[k].radius)
      return step >= world.appear_step[k] ? static_cast<int>(k) : -1;  // resources never overlap
  }
  return -1;
}

struct PoseSample {
  double t;
  int robot;
  double x, y, heading;  // heading in radians, (−π, π]
  State state;
};

struct RunOptions {
  double pose_period = 0.0;                       // s; 0 = no poses
  std::vector<PoseSample>* poses = nullptr;       // filled when pose_period > 0
  std::vector<PlacedResource>* placed = nullptr;  // where the resources went
  Swarm* final_swarm = nullptr;                   // the state at the end
};

// One full run: placement from Stream::placement, behaviour from Stream::robot of `seed`.
OccupancyTrace simulate(const Scenario& scenario, std::uint64_t seed, const RunOptions& options = {});

// The runs of simulate(scenario with θ, ρ of rules[k], seed) for every k, byte for byte, at the
// cost of far fewer steps: θ and ρ enter a run only at leave decisions, so the runs of one seed
// are one run until the first decision whose answer differs between rules, and split there
// (the rules that answer otherwise replay that step). The scenario's own θ and ρ are not used;
// each rule's is validated as simulate() would. Poses and the other RunOptions are not offered.
std::vector<OccupancyTrace> simulate_shared(const Scenario& scenario, std::uint64_t seed,
                                            std::span<const LeaveRule> rules);

std::string poses_to_csv(const std::vector<PoseSample>& poses);

}  // namespace swarmtune::sim
