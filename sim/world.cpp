#include "sim/world.h"

// The world and the swarm a run starts from: resources placed, step counts and the tables the
// step reads, robots placed without overlap. The step itself is in sim/step.cpp.

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "sim/engine.h"
#include "sim/motion.h"
#include "sim/steps.h"

namespace swarmtune::sim {

using detail::enter_stay;
using detail::kPi;
using detail::start_run;

const char* to_string(State state) {
  switch (state) {
    case State::explore: return "explore";
    case State::stay: return "stay";
    case State::back_to_resource: return "back";
  }
  return "?";
}

World::World(const Scenario& sc, std::vector<PlacedResource> placed)
    : scenario(sc), resources(std::move(placed)), ir(sc.sensors), geometry(sc) {
  dt = sc.control_step;
  steps = checked_steps("duration", sc.duration, dt);
  steps_per_sample = std::max(1L, checked_steps("sample_period", sc.sample_period, dt));
  decision_steps =
      static_cast<int>(std::max(1L, checked_steps("controller.decision_period", sc.controller.decision_period, dt)));
  avoid_steps =
      static_cast<int>(std::max(1L, checked_steps("controller.avoid_duration", sc.controller.avoid_duration, dt)));
  back_steps = static_cast<int>(std::max(1L, checked_steps("controller.back_timeout", sc.controller.back_timeout, dt)));
  speed = sc.robot.cruise_speed;
  spin_rate = 2.0 * sc.robot.cruise_speed / sc.robot.wheel_base;
  // The most events that fit in a window: one per manoeuvre, back to back.
  e_max = static_cast<double>(decision_steps) / static_cast<double>(avoid_steps);
  decision_seconds = static_cast<double>(decision_steps) * dt;
  const double r = sc.robot.body_radius;
  if (sc.controller.count_range > 0.0) {
    const double reach = 2.0 * r + sc.controller.count_range;
    count_reach2 = reach * reach;
    // Hard discs of radius r whose centres lie within `reach` of a centre cover at most the disc
    // of radius reach + r; one slot more for the wall.
    contact_slots = static_cast<int>(std::floor((reach + r) * (reach + r) / (r * r))) + 1;
    count_wall_reach = sc.arena_radius - r - sc.controller.count_range;
  }
  avoid_lo = sc.controller.avoid_angle_min_deg / 180.0;
  avoid_span = (sc.controller.avoid_angle_max_deg - sc.controller.avoid_angle_min_deg) / 180.0;
  const double reach = sc.arena_radius - r;
  arena_reach2 = reach * reach;
  contact2 = 4.0 * r * r;
  // The controller drives its wheels at ±cruise speed only, so a robot moves at most
  // cruise·dt per step, and translates or turns in a step, never both.
  max_move = sc.robot.cruise_speed * dt;
  inv_close_in = 1.0 / (2.0 * max_move);
  // The ground point (ground_offset ahead) moves with the body and swings with each turn; no
  // motion turns by more than max(spin_rate·dt, π/avoid_steps) per step, and a step either
  // translates or turns.
  const double max_turn = std::max(spin_rate * dt, std::numbers::pi / avoid_steps);
  inv_ground_step = 1.0 / std::max(max_move, sc.sensors.ground_offset * max_turn);
  // Another robot matters to robot i only through its sensors (centre distance < 2r + IR range:
  // beyond it every reading of it is exactly 0 and draws no noise) and its sweep (< 2r +
  // max_move, less). The 1e-6 m margin keeps that exact against rounding in the sensor's
  // position on the body edge (≈ 1e-16 m).
  interaction = 2.0 * r + ir.range() + 1e-6;
  // A disc whose centre is farther than 2r + max_move cannot be touched by a move of at most
  // max_move: its contact root lies beyond t = 1. The relative margin of 1e-6 (≈ 1e-7 m) keeps
  // the skip exact, far above the rounding of the root (≈ 1e-16), so the sweep's result is the
  // one it would compute with that disc included.
  sweep_reach2 = (2.0 * r + max_move) * (2.0 * r + max_move) * (1.0 + 1e-6);
  // A robot found through the start-of-step cells may have moved by max_move since.
  // Cells at least (2r + range + max_move) + max_move wide. The quiet skip's bound needs only
  // interaction + max_move, but the cells fix the order in which neighbours are summed, and with
  // it every golden hash.
  const double min_cell = (2.0 * r + ir.range() + max_move) + max_move;
  grid_n = std::max(1, static_cast<int>(std::floor(2.0 * sc.arena_radius / min_cell)));
  cell = 2.0 * sc.arena_radius / grid_n;
  grid_origin = -sc.arena_radius;
  // Below ~48 robots a scan over all of them costs less than maintaining the cells.
  use_grid = sc.robots > 48 && grid_n > 3;
  // A neighbour list of radius interaction + 2·max_move·(list_steps + ½) holds, for list_steps
  // steps, everyone who can come within interaction (two robots close in by at most 2·max_move a
  // step; the half step is slack against rounding). It is built from the 5×5 block of cells,
  // which holds everyone within 2·cell − max_move of a robot (binned at the start of the step,
  // moved at most max_move since): as many steps as fit, up to kListSteps.
  constexpr int kListSteps = 5;  // of 2 to 9 at Table 1's 100 robots, 5 did least work
  const double fit = std::floor((2.0 * cell - max_move - interaction) * inv_close_in - 0.5);
  list_steps = use_grid ? static_cast<int>(std::clamp(fit, 0.0, static_cast<double>(kListSteps))) : 0;
  use_lists = list_steps > 0;
  if (use_lists) {
    list_reach = interaction + 2.0 * max_move * (list_steps + 0.5);
    list_reach2 = list_reach * list_reach;
    list_slots = static_cast<int>(std::floor((list_reach + r) * (list_reach + r) / (r * r))) + 1;
    count_by_list = contact_slots > 0 && count_reach2 <= interaction * interaction;
  }
  noise_gain = 1.0 + kNoiseBound * sc.sensors.ir_noise;
  const double watch = std::max(0.0, sc.arena_radius - r - ir.range());
  wall_watch2 = watch * watch;
  for (std::size_t k = 0; k < resources.size(); ++k)
    appear_step.push_back(checked_steps(fmt::format("resources[{}].appears_at", k), resources[k].appears_at, dt));
}

World make_world(const Scenario& scenario, Rng& rng) {
  std::vector<PlacedResource> placed;
  std::vector<bool> fixed;
  for (const Resource& r : scenario.resources) {
    PlacedResource p{r.x.value_or(0.0), r.y.value_or(0.0), r.radius, r.appears_at, r.target};
    placed.push_back(p);
    fixed.push_back(r.x.has_value());
  }
  // Random ones: whole layouts drawn uniformly (each centre uniform over the disc that keeps its
  // resource inside the arena) and rejected as a whole if any pair is closer than the gap, so
  // accepted layouts are uniform over the valid ones. 10⁶ layouts is far beyond what a valid
  // scenario needs.
  const double gap = scenario.placement_gap;
  bool any_random = false;
  for (bool f : fixed) any_random = any_random || !f;
  if (any_random) {
    bool ok = false;
    for (int attempt = 0; attempt < 1000000 && !ok; ++attempt) {
      for (std::size_t i = 0; i < placed.size(); ++i) {
        if (fixed[i]) continue;
        const double reach = scenario.arena_radius - placed[i].radius;
        double px, py;
        do {
          px = reach * (2.0 * rng.uniform() - 1.0);
          py = reach * (2.0 * rng.uniform() - 1.0);
        } while (px * px + py * py > reach * reach);
        placed[i].x = px;
        placed[i].y = py;
      }
      ok = true;
      for (std::size_t i = 0; i < placed.size() && ok; ++i) {
        for (std::size_t j = 0; j < i && ok; ++j) {
          const double min_d = placed[i].radius + placed[j].radius + ((fixed[i] && fixed[j]) ? 0.0 : gap);
          const double ddx = placed[i].x - placed[j].x, ddy = placed[i].y - placed[j].y;
          if (ddx * ddx + ddy * ddy < min_d * min_d) ok = false;
        }
      }
    }
    if (!ok)
      throw std::runtime_error(
          fmt::format("could not place the resources without overlap in arena_radius {} m "
                      "with placement_gap {} m",
                      scenario.arena_radius, gap));
  }
  return World(scenario, std::move(placed));
}

double density_estimate(const ControllerParams& params, double e_max, int events) {
  const double ref = params.density == DensityMode::events_max ? e_max : params.c_ref;
  return std::min(1.0, static_cast<double>(events) / ref);
}

namespace {

Swarm allocate(const World& world, std::size_t n) {
  Swarm w;
  w.x.assign(n, 0.0);
  w.y.assign(n, 0.0);
  w.robot.assign(n, RobotState{});
  w.contacts.assign(n * static_cast<std::size_t>(world.contact_slots), 0);
  w.contact_count.assign(world.contact_slots > 0 ? n : 0, 0);
  w.count_quiet.assign(world.contact_slots > 0 ? n : 0, 0);
  const auto cells = static_cast<std::size_t>(world.grid_n) * static_cast<std::size_t>(world.grid_n);
  w.cell_start.assign(cells + 1, 0);
  w.cell_cursor.assign(cells, 0);
  w.cell_items.assign(n, 0);
  w.robot_cell.assign(n, 0);
  w.list.assign(world.use_lists ? n * static_cast<std::size_t>(world.list_slots) : 0, 0);
  w.list_size.assign(world.use_lists ? n : 0, 0);
  w.list_built.assign(world.use_lists ? n : 0, Swarm::kNeverBuilt);
  // Hard discs: at most ~ (interaction / r)² others fit within the interaction distance.
  w.scratch.assign(n, 0.0);
  w.kept.assign(n, 0);
  w.nd2.assign(n + 1, 0.0);
  w.nx.assign(n + 1, 0.0);
  w.ny.assign(n + 1, 0.0);
  return w;
}

// Uniform non-overlapping positions inside the disc of radius `reach` about (cx, cy); `keep_off`
// rejects positions whose body touches an existing resource.
void place_robots(const World& world, Swarm& w, double cx, double cy, double reach, bool keep_off, Rng& prng) {
  const double r = world.scenario.robot.body_radius;
  const std::size_t n = w.x.size();
  constexpr long kAttempts = 2'000'000;
  long attempts = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bool ok = false;
    while (!ok) {
      if (++attempts > kAttempts)
        throw std::runtime_error(fmt::format("could not place {} robots without overlap (placed {})", n, i));
      const double px = cx + reach * (2.0 * prng.uniform() - 1.0);
      const double py = cy + reach * (2.0 * prng.uniform() - 1.0);
      if ((px - cx) * (px - cx) + (py - cy) * (py - cy) > reach * reach) continue;
      if (px * px + py * py > world.arena_reach2) continue;
      ok = true;
      for (std::size_t j = 0; j < i && ok; ++j) {
        const double ddx = px - w.x[j], ddy = py - w.y[j];
        if (ddx * ddx + ddy * ddy < world.contact2) ok = false;
      }
      if (ok && keep_off) {
        for (const PlacedResource& res : world.resources) {
          const double ddx = px - res.x, ddy = py - res.y;
          const double min_d = res.radius + r;
          if (ddx * ddx + ddy * ddy < min_d * min_d) ok = false;
        }
      }
      if (ok) {
        w.x[i] = px;
        w.y[i] = py;
        const double h = 2.0 * kPi * prng.uniform();
        w.robot[i].c = std::cos(h);
        w.robot[i].s = std::sin(h);
      }
    }
  }
}

}  // namespace

Swarm make_swarm(const World& world, Rng& prng, Rng& rng) {
  const auto n = static_cast<std::size_t>(world.scenario.robots);
  Swarm w = allocate(world, n);
  const bool keep_off = world.scenario.initial_placement == Placement::outside_resources;
  place_robots(world, w, 0.0, 0.0, world.scenario.arena_radius - world.scenario.robot.body_radius, keep_off, prng);
  for (std::size_t i = 0; i < n; ++i) {
    start_run(world, w, i, rng);
  }
  return w;
}

Swarm make_swarm_on_resource(const World& world, int resource, int count, Rng& prng, Rng& rng) {
  Swarm w = allocate(world, static_cast<std::size_t>(count));
  const PlacedResource& res = world.resources.at(static_cast<std::size_t>(resource));
  place_robots(world, w, res.x, res.y, res.radius - world.scenario.robot.body_radius, false, prng);
  for (std::size_t i = 0; i < w.x.size(); ++i) {
    start_run(world, w, i, rng);
    enter_stay(world, w, i, resource);
  }
  return w;
}

std::string poses_to_csv(const std::vector<PoseSample>& poses) {
  std::string out = "t,robot,x,y,heading,state\n";
  for (const PoseSample& p : poses)
    out += fmt::format("{},{},{:.5f},{:.5f},{:.4f},{}\n", p.t, p.robot, p.x, p.y, p.heading, to_string(p.state));
  return out;
}

Engine robot_engine() {
  return Engine([](const Scenario& scenario, std::uint64_t seed) { return simulate(scenario, seed); },
                [](const Scenario& scenario, std::uint64_t seed, std::span<const LeaveRule> rules) {
                  return simulate_shared(scenario, seed, rules);
                });
}

}  // namespace swarmtune::sim
