// One control step of every robot, by phase, and the runs made of steps (simulate,
// simulate_shared). A step reads the ground sensor and runs the controller's state machine
// (decide), reads the front IR sensors of a robot on a straight run and starts an avoidance when
// one fires (sense), then moves it by the swept disc or turns it (move); collisions counted by
// proximity are counted in a pass of their own before anyone moves (count). Each robot's
// phases run before the next robot's, in index order, which is what the traces depend on.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include "sim/motion.h"
#include "sim/neighbours.h"
#include "sim/sensors.h"
#include "sim/steps.h"
#include "sim/world.h"

namespace swarmtune::sim {

namespace detail {
namespace {

// Only for the random run lengths, whose mean validate() bounds; every configured time goes
// through checked_steps (sim/steps.h).
long to_steps(double seconds, double dt) { return std::lround(seconds / dt); }

}  // namespace

void start_rotation(Swarm& w, std::size_t i, Motion motion, double angle, int steps) {
  // `angle` signed (counter-clockwise positive), spread evenly over `steps` control steps.
  RobotState& r = w.robot[i];
  const double per_step = angle / steps;
  r.motion = motion;
  r.motion_left = steps;
  r.rc = std::cos(per_step);
  r.rs = std::sin(per_step);
}

void start_run(const World& world, Swarm& w, std::size_t i, Rng& rng) {
  // A straight run of exponentially distributed length; renormalise the heading, which drifts
  // by rounding during turns.
  RobotState& r = w.robot[i];
  const double norm = 1.0 / std::sqrt(r.c * r.c + r.s * r.s);
  r.c *= norm;
  r.s *= norm;
  r.motion = Motion::forward;
  const long steps = std::max(1L, to_steps(rng.exponential(world.scenario.controller.mean_run_duration), world.dt));
  r.motion_left = static_cast<std::int32_t>(std::min(steps, 1L << 30));
  r.rc = 1.0;
  r.rs = 0.0;
}

void start_turn(const World& world, Swarm& w, std::size_t i, Rng& rng) {
  // Random-walk turn on the spot: angle uniform in (−π, π] at the cruise spin rate.
  const double angle = kPi * (2.0 * rng.uniform() - 1.0);
  const int steps = std::max(1, static_cast<int>(std::ceil(std::fabs(angle) / (world.spin_rate * world.dt))));
  start_rotation(w, i, Motion::turn, angle, steps);
}

void start_u_turn(const World& world, Swarm& w, std::size_t i, Rng& rng) {
  const double sign = rng.uniform() < 0.5 ? -1.0 : 1.0;
  const int steps = std::max(1, static_cast<int>(std::ceil(kPi / (world.spin_rate * world.dt))));
  start_rotation(w, i, Motion::u_turn, sign * kPi, steps);
}

void enter_stay(const World& world, Swarm& w, std::size_t i, int resource) {
  RobotState& r = w.robot[i];
  r.state = State::stay;
  r.home = static_cast<std::int8_t>(resource);
  r.decision_left = world.decision_steps;
  r.events = 0;
}

}  // namespace detail

namespace {

using detail::count_contacts;
using detail::enter_stay;
using detail::gather_neighbours;
using detail::kPi;
using detail::start_rotation;
using detail::start_run;
using detail::start_turn;
using detail::start_u_turn;
using detail::sweep;
using detail::update_grid;

// Front sensors (17°, 50°, 310°, 343°): the ones that see what a forward run would hit.
constexpr int kFrontLeft0 = 0, kFrontLeft1 = 1, kFrontRight1 = 6, kFrontRight0 = 7;
constexpr std::array<int, 4> kFrontSensors = {kFrontLeft0, kFrontLeft1, kFrontRight1, kFrontRight0};

// resource_at, plus how many further steps the answer certainly holds.
[[gnu::always_inline]] inline int ground_reading(const World& world, double px, double py, long step,
                                                 std::int32_t& quiet_steps) {
  int found = -1;
  double clearance = std::numeric_limits<double>::infinity();
  long horizon = std::numeric_limits<long>::max();
  for (std::size_t k = 0; k < world.resources.size(); ++k) {
    const PlacedResource& r = world.resources[k];
    const double dx = px - r.x, dy = py - r.y;
    const double dist = std::sqrt(dx * dx + dy * dy);
    clearance = std::min(clearance, std::fabs(dist - r.radius));
    const bool exists = step >= world.appear_step[k];
    if (!exists) horizon = std::min(horizon, world.appear_step[k] - step - 1);
    if (dist <= r.radius && exists) found = static_cast<int>(k);
  }
  // Truncation is floor here (the value is ≥ 0) and avoids a libm call without SSE4.1.
  const double steps = std::min({clearance * world.inv_ground_step, static_cast<double>(horizon), 1e6});
  quiet_steps = steps > 0.0 ? static_cast<std::int32_t>(steps) : 0;
  return found;
}

// The per-robot arrays a step reads and writes, through local pointers taken once per step:
// RobotState's int8 fields are character types, which may alias anything, so through the vectors
// every store to one would make the compiler reload the vectors' data pointers.
struct StepArrays {
  explicit StepArrays(Swarm& w)
      : x(w.x.data()), y(w.y.data()), robot(w.robot.data()), nx(w.nx.data()), ny(w.ny.data()), nd2(w.nd2.data()) {}
  double* const x;
  double* const y;
  RobotState* const robot;
  const double* const nx;
  const double* const ny;
  const double* const nd2;
};

// The values a step reads for every robot, taken once per step: read through `world` inside
// the loop, each would be loaded again after every store through the arrays, which may alias it.
struct StepConstants {
  explicit StepConstants(const World& world)
      : ground(world.scenario.sensors.ground_offset),
        threshold(world.scenario.sensors.ir_threshold),
        r(world.scenario.robot.body_radius),
        two_r(2.0 * world.scenario.robot.body_radius),
        move(world.speed * world.dt),
        arena_radius(world.scenario.arena_radius),
        wall_watch2(world.wall_watch2),
        noise_gain(world.noise_gain),
        count_by_proximity(world.contact_slots > 0),
        count_walls(world.scenario.controller.count_walls) {}
  const double ground;            // ground sensor ahead of the centre, m
  const double threshold;         // IR reading that starts an avoidance
  const double r, two_r;          // body radius, and the centre distance at contact
  const double move;              // a forward step, m
  const double arena_radius;      // m
  const double wall_watch2;       // squared distance from the centre beyond which the wall is read
  const double noise_gain;        // the most IR noise multiplies a reading by
  const bool count_by_proximity;  // else avoidance starts are the collisions
  const bool count_walls;
};

// --- Count: collisions by proximity, when they are not the avoidance manoeuvres themselves,
// for every robot at its resource at the start of the step, before anyone moves.
// A robot nobody could reach since its last count (count_contacts' bound) keeps its empty list.
void count_collisions(const World& world, Swarm& w) {
  std::int32_t* const quiet = w.count_quiet.data();
  for (std::size_t i = 0; i < w.x.size(); ++i) {
    if (w.robot[i].state == State::explore) {
      w.contact_count[i] = 0;
      quiet[i] = 0;
    } else if (quiet[i] > 0) {
      --quiet[i];
    } else {
      count_contacts(world, w, i);
    }
  }
}

// --- The ground sensor: the resource under the robot's ground point, -1 for none. The point
// moves at most ground_step per step, so its reading cannot change before it has covered its
// clearance to the nearest resource edge (or a resource appears).
[[gnu::always_inline]] inline int read_ground(const World& world, const StepConstants& k, const StepArrays& a,
                                              std::size_t i, long now) {
  RobotState& r = a.robot[i];
  if (r.ground_quiet > 0) {
    --r.ground_quiet;
    return r.ground;
  }
  std::int32_t quiet_steps = 0;
  const int g = ground_reading(world, a.x[i] + k.ground * r.c, a.y[i] + k.ground * r.s, now, quiet_steps);
  r.ground = static_cast<std::int8_t>(g);
  r.ground_quiet = quiet_steps;
  return g;
}

// --- Decide: the controller's state machine (paper, Materials and Methods) on ground reading g.
// `leaves(density, u)` answers a leave decision.
template <class Leaves>
[[gnu::always_inline]] inline void decide(const World& world, Swarm& w, const StepArrays& a, std::size_t i, int g,
                                          Rng& rng, Leaves& leaves) {
  RobotState& r = a.robot[i];
  switch (r.state) {
    case State::explore:
      if (r.leaving >= 0 && g != r.leaving) r.leaving = -1;  // off the resource it left
      if (r.leaving < 0 && g >= 0) enter_stay(world, w, i, g);
      break;
    case State::stay:
      // The 30 s window runs on the clock while the robot is at its resource, Stay and
      // BackToResource alike; a decision that falls due during BackToResource is taken on
      // the first step back in Stay.
      --r.decision_left;
      if (g != r.home) {
        r.state = State::back_to_resource;
        r.back_left = world.back_steps;
        start_u_turn(world, w, i, rng);
      } else if (r.decision_left <= 0) {
        const int events = r.events;
        const double density = density_estimate(world.scenario.controller, world.e_max, events);
        ++w.decisions;
        w.sum_events += events;
        w.sum_events2 += static_cast<double>(events) * events;
        w.sum_density += density;
        if (leaves(density, rng.uniform())) {
          ++w.leaves;
          r.state = State::explore;
          r.leaving = r.home;
          r.home = -1;
        } else {
          r.decision_left = world.decision_steps;
          r.events = 0;
        }
      }
      break;
    case State::back_to_resource:
      // "The robot performs a U-turn then keeps turning on the spot until it detects the
      // resource again" (Materials and Methods): the ground sensor is read only once the
      // U-turn is complete, so a robot that stepped off the rim always ends up facing back
      // into the resource instead of driving off along the rim.
      --r.decision_left;
      if (g == r.home && r.motion != Motion::u_turn) {
        r.state = State::stay;
        start_run(world, w, i, rng);
      } else if (--r.back_left <= 0) {
        r.state = State::explore;
        r.home = -1;
        start_run(world, w, i, rng);
      }
      break;
  }
}

// --- Sense: a robot on a straight run gathers its neighbours, reads its front IR sensors and
// starts an avoidance when one fires; else its run counts down. Returns how many neighbours
// it gathered (into w.nx, w.ny, w.nd2), which the move's swept disc reuses.
[[gnu::always_inline]] inline int sense_front(const World& world, const StepConstants& k, Swarm& w, const StepArrays& a,
                                              std::size_t i, Rng& rng, ProximityReadings& prox) {
  RobotState& r = a.robot[i];
  int count = 0;
  const bool quiet = r.quiet > 0;  // counts time, whatever the robot is doing
  if (quiet) --r.quiet;
  if (r.motion != Motion::forward) return count;
  // Two robots close in by at most 2·max_move per step, so a robot whose nearest neighbour
  // was d away cannot meet anyone within `interaction` for (d − interaction)/(2·max_move)
  // steps: skip the search until then (exact, not an approximation).
  if (!quiet) {
    double nearest = 0.0;
    count = gather_neighbours(world, w, i, nearest);
    r.quiet = detail::steps_out_of_reach(world, nearest, world.interaction, 0.0);
  }
  bool avoid = false;
  // Sensing is skipped only where no front reading could pass the threshold, noise
  // included: a robot at centre distance d adds at most response(d − 2r) to any sensor
  // (the sensor sits on the body edge, the aperture factor is ≤ 1, the response falls with
  // distance), the wall at most response(R − |p| − r), and noise multiplies the robots' sum
  // and the wall's reading by at most noise_gain.
  double bound = 0.0;
  for (int j = 0; j < count; ++j) bound += world.ir(std::sqrt(a.nd2[j]) - k.two_r);
  const double radius2 = a.x[i] * a.x[i] + a.y[i] * a.y[i];
  if (radius2 > k.wall_watch2) bound += world.ir(k.arena_radius - std::sqrt(radius2) - k.r);
  if (bound * k.noise_gain > k.threshold) {
    read_proximity(world.geometry, world.ir, a.x[i], a.y[i], r.c, r.s, a.nx, a.ny, count, &rng, prox, kFrontSensors);
    int best = kFrontLeft0;
    for (int s : {kFrontLeft1, kFrontRight1, kFrontRight0})
      if (prox.total(s) > prox.total(best)) best = s;
    if (prox.total(best) > k.threshold) {
      avoid = true;
      const auto b = static_cast<std::size_t>(best);
      const bool by_robot = prox.robots[b] >= prox.wall[b];
      if (by_robot) ++w.robot_events;
      else ++w.wall_events;
      // A collision for D, unless collisions are counted by proximity (count_collisions).
      if (!k.count_by_proximity && (by_robot || k.count_walls)) ++r.events;
      const double left = prox.total(kFrontLeft0) + prox.total(kFrontLeft1);
      const double right = prox.total(kFrontRight0) + prox.total(kFrontRight1);
      const double sign = left > right ? -1.0 : 1.0;  // obstacle on the left: turn clockwise
      const double angle = kPi * (world.avoid_lo + world.avoid_span * rng.uniform());
      start_rotation(w, i, Motion::avoid, sign * angle, world.avoid_steps);
    }
  }
  if (!avoid && --r.motion_left <= 0) start_turn(world, w, i, rng);
  return count;
}

// --- Move: forward by the swept disc against the `count` gathered neighbours and the wall, or
// one step of the current turn, ending it when its steps are done.
[[gnu::always_inline]] inline void move(const World& world, const StepConstants& k, Swarm& w, const StepArrays& a,
                                        std::size_t i, int count, Rng& rng) {
  RobotState& r = a.robot[i];
  if (r.motion == Motion::forward) {
    const double ddx = k.move * r.c;
    const double ddy = k.move * r.s;
    const double t = sweep(world, w, count, a.x[i], a.y[i], ddx, ddy);
    a.x[i] += t * ddx;
    a.y[i] += t * ddy;
    return;
  }
  const double c0 = r.c;
  r.c = c0 * r.rc - r.s * r.rs;
  r.s = r.s * r.rc + c0 * r.rs;
  if (r.motion != Motion::spin && --r.motion_left <= 0) {
    if (r.motion == Motion::u_turn) {
      r.motion = Motion::spin;  // keep turning the same way until the resource shows
      r.motion_left = -1;
    } else {
      start_run(world, w, i, rng);
    }
  }
}

// One control step for every robot. `leaves(density, u)` answers a leave decision: whether a robot
// whose density estimate is `density` leaves when its uniform draw is `u` (step: u < Q(θ, ρ, D)
// of the scenario's controller; simulate_shared: the same for the rules still sharing the run).
template <class Leaves>
void step_with(const World& world, Swarm& w, Rng& rng, Leaves&& leaves) {
  const StepConstants k(world);
  if (world.use_grid) update_grid(world, w);
  if (k.count_by_proximity) count_collisions(world, w);
  const StepArrays a(w);
  const std::size_t n = w.x.size();
  const long now = w.step;
  ProximityReadings prox;
  for (std::size_t i = 0; i < n; ++i) {
    const int g = read_ground(world, k, a, i, now);
    decide(world, w, a, i, g, rng, leaves);
    const int count = sense_front(world, k, w, a, i, rng, prox);
    move(world, k, w, a, i, count, rng);
  }
  ++w.step;
}

void record_sample(const World& world, const Swarm& w, OccupancyTrace& trace) {
  const std::size_t cols = trace.columns();
  const std::size_t base = trace.counts.size();
  trace.counts.resize(base + cols, 0.0);
  // A robot is on a resource when its centre is (what an overhead camera counts).
  for (std::size_t i = 0; i < w.x.size(); ++i)
    trace.counts[base + static_cast<std::size_t>(resource_at(world, w.x[i], w.y[i], w.step) + 1)] += 1.0;
  trace.times.push_back(static_cast<double>(w.step) * world.dt);
}

void record_poses(const World& world, const Swarm& w, std::vector<PoseSample>& poses) {
  const double t = static_cast<double>(w.step) * world.dt;
  for (std::size_t i = 0; i < w.x.size(); ++i)
    poses.push_back({t, static_cast<int>(i), w.x[i], w.y[i], std::atan2(w.robot[i].s, w.robot[i].c), w.robot[i].state});
}

// An empty trace of `world`'s run, its storage reserved for every sample.
OccupancyTrace empty_trace(const World& world) {
  OccupancyTrace trace;
  trace.robots = world.scenario.robots;
  trace.resources = static_cast<int>(world.resources.size());
  trace.target = world.scenario.target_index();
  trace.duration = static_cast<double>(world.steps) * world.dt;
  for (const PlacedResource& p : world.resources) trace.appears_at.push_back(p.appears_at);
  const auto samples = static_cast<std::size_t>(world.steps / world.steps_per_sample) + 1;
  trace.times.reserve(samples);
  trace.counts.reserve(samples * trace.columns());
  return trace;
}

// Whether a leave decision can fall in the next step: a robot decides when it is in Stay at the
// start of a step with its window at most one step from running out (the state machine moves a
// robot into Stay only with a fresh window, or from BackToResource, which decides a step later).
bool decision_due(const Swarm& w) {
  for (const RobotState& r : w.robot)
    if (r.state == State::stay && r.decision_left <= 1) return true;
  return false;
}

}  // namespace

void step(const World& world, Swarm& w, Rng& rng) {
  const double theta = world.scenario.controller.theta, rho = world.scenario.controller.rho;
  const LeaveUnit unit = world.scenario.controller.leave_unit;
  const double window = world.decision_seconds;
  step_with(world, w, rng, [=](double density, double u) {
    return u < decision_leave_probability(unit, window, theta, rho, density);
  });
}

OccupancyTrace simulate(const Scenario& scenario, std::uint64_t seed, const RunOptions& options) {
  validate(scenario);
  Rng placement(derive_seed(seed, {stream_id(Stream::placement)}));
  Rng rng(derive_seed(seed, {stream_id(Stream::robot)}));
  const World world = make_world(scenario, placement);
  Swarm swarm = make_swarm(world, placement, rng);
  OccupancyTrace trace = empty_trace(world);

  const long pose_every =
      options.pose_period > 0.0 ? std::max(1L, checked_steps("pose_period", options.pose_period, world.dt)) : 0;
  record_sample(world, swarm, trace);
  if (pose_every) record_poses(world, swarm, *options.poses);
  while (swarm.step < world.steps) {
    step(world, swarm, rng);
    if (swarm.step % world.steps_per_sample == 0) record_sample(world, swarm, trace);
    if (pose_every && swarm.step % pose_every == 0) record_poses(world, swarm, *options.poses);
  }
  if (options.placed) *options.placed = world.resources;
  if (options.final_swarm) *options.final_swarm = std::move(swarm);
  return trace;
}

std::vector<OccupancyTrace> simulate_shared(const Scenario& scenario, std::uint64_t seed,
                                            std::span<const LeaveRule> rules) {
  std::vector<OccupancyTrace> out(rules.size());
  if (rules.empty()) return out;
  Scenario checked = scenario;
  for (const LeaveRule& rule : rules) {  // what simulate() would refuse, it refuses here
    checked.controller.theta = rule.theta;
    checked.controller.rho = rule.rho;
    validate(checked);
  }
  Rng placement(derive_seed(seed, {stream_id(Stream::placement)}));
  Rng start_rng(derive_seed(seed, {stream_id(Stream::robot)}));
  const World world = make_world(checked, placement);  // placement never reads θ or ρ
  const LeaveUnit unit = world.scenario.controller.leave_unit;
  const double window = world.decision_seconds;

  // A branch: one run standing in for the rules in `members`, all of which have answered every
  // decision so far alike. Branches split where a decision's answers differ; the rules that
  // answered otherwise replay that step from its start, taken before any step that can decide.
  struct Branch {
    Swarm swarm;
    Rng rng;
    OccupancyTrace trace;
    std::vector<std::uint32_t> members;
  };
  std::vector<Branch> pending;
  {
    Branch first{make_swarm(world, placement, start_rng), start_rng, empty_trace(world), {}};
    first.members.resize(rules.size());
    for (std::uint32_t k = 0; k < first.members.size(); ++k) first.members[k] = k;
    record_sample(world, first.swarm, first.trace);
    pending.push_back(std::move(first));
  }
  Swarm before;  // the branch at the start of a deciding step
  Rng before_rng;
  std::vector<std::vector<std::uint32_t>> split_off;  // members that answered otherwise, this step
  std::vector<std::uint32_t> kept;
  while (!pending.empty()) {
    Branch b = std::move(pending.back());
    pending.pop_back();
    while (b.swarm.step < world.steps) {
      const bool due = b.members.size() > 1 && decision_due(b.swarm);  // one rule left: it cannot split
      std::size_t samples_before = 0;
      if (due) {
        before = b.swarm;
        before_rng = b.rng;
        samples_before = b.trace.times.size();
      }
      split_off.clear();
      step_with(world, b.swarm, b.rng, [&](double density, double u) {
        auto answer_of = [&](std::uint32_t m) {
          return u < decision_leave_probability(unit, window, rules[m].theta, rules[m].rho, density);
        };
        const bool answer = answer_of(b.members.front());
        std::size_t k = 1;
        while (k < b.members.size() && answer_of(b.members[k]) == answer) ++k;
        if (k == b.members.size()) return answer;  // unanimous: the usual case
        kept.assign(b.members.begin(), b.members.begin() + static_cast<std::ptrdiff_t>(k));
        std::vector<std::uint32_t> other;
        for (; k < b.members.size(); ++k) (answer_of(b.members[k]) == answer ? kept : other).push_back(b.members[k]);
        split_off.push_back(std::move(other));
        b.members.swap(kept);
        return answer;
      });
      for (std::vector<std::uint32_t>& members : split_off) {
        if (!due) throw std::logic_error("simulate_shared: a decision fell in a step decision_due ruled out");
        Branch replay{before, before_rng, empty_trace(world), std::move(members)};
        const std::size_t columns = replay.trace.columns();
        replay.trace.times.assign(b.trace.times.begin(),
                                  b.trace.times.begin() + static_cast<std::ptrdiff_t>(samples_before));
        replay.trace.counts.assign(b.trace.counts.begin(),
                                   b.trace.counts.begin() + static_cast<std::ptrdiff_t>(samples_before * columns));
        pending.push_back(std::move(replay));
      }
      if (b.swarm.step % world.steps_per_sample == 0) record_sample(world, b.swarm, b.trace);
    }
    for (std::size_t k = 1; k < b.members.size(); ++k) out[b.members[k]] = b.trace;
    out[b.members.front()] = std::move(b.trace);
  }
  return out;
}

}  // namespace swarmtune::sim
