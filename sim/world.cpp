#include "sim/world.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <fmt/format.h>

#include "sim/engine.h"
#include "sim/kinematics.h"
#include "sim/steps.h"

namespace swarmtune::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// Only for the random run lengths, whose mean validate() bounds; every configured time goes
// through checked_steps (sim/steps.h).
long to_steps(double seconds, double dt) { return std::lround(seconds / dt); }

// Front sensors (17°, 50°, 310°, 343°): the ones that see what a forward run would hit.
constexpr int kFrontLeft0 = 0, kFrontLeft1 = 1, kFrontRight1 = 6, kFrontRight0 = 7;
constexpr std::array<int, 4> kFrontSensors = {kFrontLeft0, kFrontLeft1, kFrontRight1, kFrontRight0};

void start_rotation(Swarm& w, std::size_t i, Motion motion, double angle, int steps) {
  // `angle` signed (counter-clockwise positive), spread evenly over `steps` control steps.
  const double per_step = angle / steps;
  w.motion[i] = motion;
  w.motion_left[i] = steps;
  w.rc[i] = std::cos(per_step);
  w.rs[i] = std::sin(per_step);
}

void start_run(const World& world, Swarm& w, std::size_t i, Rng& rng) {
  // A straight run of exponentially distributed length; renormalise the heading, which drifts
  // by rounding during turns.
  const double norm = 1.0 / std::sqrt(w.c[i] * w.c[i] + w.s[i] * w.s[i]);
  w.c[i] *= norm;
  w.s[i] *= norm;
  w.motion[i] = Motion::forward;
  const long steps = std::max(1L, to_steps(rng.exponential(world.scenario.controller.mean_run_duration), world.dt));
  w.motion_left[i] = static_cast<std::int32_t>(std::min(steps, 1L << 30));
  w.rc[i] = 1.0;
  w.rs[i] = 0.0;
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
  w.state[i] = State::stay;
  w.home[i] = static_cast<std::int8_t>(resource);
  w.decision_left[i] = world.decision_steps;
  w.events[i] = 0;
}

void build_grid(const World& world, Swarm& w) {
  const std::size_t n = w.x.size();
  const int g = world.grid_n;
  const double inv = 1.0 / world.cell;
  std::int32_t* __restrict start = w.cell_start.data();
  std::int32_t* __restrict cursor = w.cell_cursor.data();
  std::int32_t* __restrict items = w.cell_items.data();
  std::int32_t* __restrict robot_cell = w.robot_cell.data();
  const std::size_t cells = w.cell_cursor.size();
  std::fill(start, start + cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = std::clamp(static_cast<int>((w.x[i] - world.grid_origin) * inv), 0, g - 1);
    const int cy = std::clamp(static_cast<int>((w.y[i] - world.grid_origin) * inv), 0, g - 1);
    const int cellid = cy * g + cx;
    robot_cell[i] = cellid;
    ++start[static_cast<std::size_t>(cellid) + 1];
  }
  // Prefix sums: cell c spans [start[c], start[c + 1]); fill in robot order (stable).
  std::int32_t sum = 0;
  for (std::size_t c = 0; c < cells; ++c) {
    cursor[c] = sum;
    sum += start[c + 1];
    start[c + 1] = sum;
  }
  for (std::size_t i = 0; i < n; ++i)
    items[cursor[static_cast<std::size_t>(robot_cell[i])]++] = static_cast<std::int32_t>(i);
}

// Robots within `world.interaction` of robot i (their current positions), into w.nx / w.ny, in
// increasing index order (scan) or block order (cells): the order in which their readings are
// summed. Also reports a lower bound on the distance to the nearest other robot anywhere.
// Inlined into both step loops (step and simulate_shared), as it was into the one before.
[[gnu::always_inline]] inline int gather_neighbours(const World& world, Swarm& w, std::size_t i, double& nearest) {
  const double xi = w.x[i], yi = w.y[i];
  const double reach2 = world.interaction * world.interaction;
  double nearest2 = std::numeric_limits<double>::infinity();
  int count = 0;
  const double* __restrict px = w.x.data();
  const double* __restrict py = w.y.data();
  double* __restrict nx = w.nx.data();
  double* __restrict ny = w.ny.data();
  double* __restrict nd2 = w.nd2.data();
  if (!world.use_grid) {
    // Squared distances and the indices of those within reach, then their positions.
    // d2 = 0 only for robot i itself (hard discs never coincide). The scalar tail writes every
    // index and keeps it by advancing the count only if it is within reach (branch-free).
    const std::size_t n = w.x.size();
    double* __restrict d2s = w.scratch.data();
    std::int32_t* __restrict kept = w.kept.data();
    std::size_t j = 0;
#if defined(__SSE2__)
    // Two robots per instruction: the squared distances, the minimum over the others (exact in
    // any order: no NaNs, no ties that min could break differently) and a 2-bit mask of those
    // within reach, whose bits keep the two indices in increasing order, branch-free.
    const __m128d vxi = _mm_set1_pd(xi), vyi = _mm_set1_pd(yi);
    const __m128d vreach2 = _mm_set1_pd(reach2), vzero = _mm_setzero_pd();
    const __m128d vinf = _mm_set1_pd(std::numeric_limits<double>::infinity());
    __m128d vnear = vinf;
    for (; j + 2 <= n; j += 2) {
      const __m128d dx = _mm_sub_pd(_mm_loadu_pd(px + j), vxi);
      const __m128d dy = _mm_sub_pd(_mm_loadu_pd(py + j), vyi);
      const __m128d d2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
      _mm_storeu_pd(d2s + j, d2);
      const __m128d other = _mm_cmpgt_pd(d2, vzero);
      vnear = _mm_min_pd(vnear, _mm_or_pd(_mm_and_pd(other, d2), _mm_andnot_pd(other, vinf)));
      const int mask = _mm_movemask_pd(_mm_and_pd(other, _mm_cmplt_pd(d2, vreach2)));
      kept[count] = static_cast<std::int32_t>(j);
      count += mask & 1;
      kept[count] = static_cast<std::int32_t>(j + 1);
      count += mask >> 1;
    }
    nearest2 = std::min(_mm_cvtsd_f64(vnear), _mm_cvtsd_f64(_mm_unpackhi_pd(vnear, vnear)));
#endif
    for (; j < n; ++j) {
      const double dx = px[j] - xi, dy = py[j] - yi;
      const double d2 = dx * dx + dy * dy;
      d2s[j] = d2;
      kept[count] = static_cast<std::int32_t>(j);
      const bool other = d2 > 0.0;
      count += (other & (d2 < reach2)) ? 1 : 0;
      nearest2 = other && d2 < nearest2 ? d2 : nearest2;
    }
    for (int k = 0; k < count; ++k) {
      const auto m = static_cast<std::size_t>(kept[k]);
      nx[k] = px[m];
      ny[k] = py[m];
      nd2[k] = d2s[m];
    }
  } else {
    const int g = world.grid_n;
    const int cellid = w.robot_cell[i];
    const int cx = cellid % g;
    const int cy = cellid / g;
    // The block's cells of one row are contiguous in row-major order, and so are their robots
    // in cell_items: one range per row, in the same order as cell by cell.
    const int x0 = std::max(0, cx - 1), x1 = std::min(g - 1, cx + 1);
    const std::int32_t* __restrict start = w.cell_start.data();
    const std::int32_t* __restrict items = w.cell_items.data();
    for (int yy = std::max(0, cy - 1); yy <= std::min(g - 1, cy + 1); ++yy) {
      const std::int32_t end = start[yy * g + x1 + 1];
      for (std::int32_t k = start[yy * g + x0]; k < end; ++k) {
        const auto j = static_cast<std::size_t>(items[k]);
        const double dx = px[j] - xi, dy = py[j] - yi;
        const double d2 = dx * dx + dy * dy;
        nx[count] = px[j];
        ny[count] = py[j];
        nd2[count] = d2;
        const bool other = d2 > 0.0;
        count += (other & (d2 < reach2)) ? 1 : 0;
        nearest2 = other && d2 < nearest2 ? d2 : nearest2;
      }
    }
    // A robot outside the 3×3 block started this step beyond one of the block's edges (cells are
    // binned from start-of-step positions, robot i has not moved yet) and has moved at most
    // max_move since; a side with no cells beyond it bounds nothing.
    const double inf = std::numeric_limits<double>::infinity();
    const double left = world.grid_origin + (cx - 1) * world.cell;
    const double bottom = world.grid_origin + (cy - 1) * world.cell;
    const double to_edge = std::min({cx >= 2 ? xi - left : inf, cx + 2 < g ? left + 3.0 * world.cell - xi : inf,
                                     cy >= 2 ? yi - bottom : inf, cy + 2 < g ? bottom + 3.0 * world.cell - yi : inf});
    const double outside = std::max(0.0, to_edge - world.max_move);
    nearest2 = std::min(nearest2, outside * outside);
  }
  nearest = std::sqrt(nearest2);
  return count;
}

// Largest t in [0, 1] such that the disc moving from p by t·d touches neither the discs at
// (nx, ny) (centre distance ≥ 2r) nor the wall (|p + t·d| ≤ R − r). Each constraint is the
// smaller root of a quadratic in t; a pair already moving apart (b ≥ 0) constrains nothing.
// Inlined into both step loops (step and simulate_shared), as it was into the one before.
[[gnu::always_inline]] inline double sweep(const World& world, const Swarm& w, int count, double px, double py,
                                           double dx, double dy) {
  const double a = dx * dx + dy * dy;
  if (a == 0.0) return 0.0;
  double t = 1.0;
  for (int k = 0; k < count; ++k) {
    if (w.nd2[static_cast<std::size_t>(k)] > world.sweep_reach2) continue;  // cannot be touched this step
    const double wx = px - w.nx[static_cast<std::size_t>(k)];
    const double wy = py - w.ny[static_cast<std::size_t>(k)];
    const double b = 2.0 * (wx * dx + wy * dy);
    if (b >= 0.0) continue;
    const double c = wx * wx + wy * wy - world.contact2;
    const double disc = b * b - 4.0 * a * c;
    if (disc <= 0.0) continue;
    const double root = (-b - std::sqrt(disc)) / (2.0 * a);
    if (root < t) t = std::max(0.0, root);
  }
  // The wall: constrain whenever the end point would be outside (a + b + c is |p + d|² − reach²),
  // which covers a chord that starts at the wall almost tangentially and leaves again.
  const double b = 2.0 * (px * dx + py * dy);
  const double c = px * px + py * py - world.arena_reach2;
  if (c > 0.0 || a + b + c > 0.0) {
    const double disc = std::max(0.0, b * b - 4.0 * a * c);
    const double root = (-b + std::sqrt(disc)) / (2.0 * a);
    if (root < t) t = std::max(0.0, root);
  }
  return t;
}

}  // namespace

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
  // Cells at least (2r + range + max_move) + max_move wide, as before the margin above was
  // tightened, so the cells, and with them the order in which neighbours are summed, stay
  // the same (the quiet skip's bound needs only interaction + max_move).
  const double min_cell = (2.0 * r + ir.range() + max_move) + max_move;
  grid_n = std::max(1, static_cast<int>(std::floor(2.0 * sc.arena_radius / min_cell)));
  cell = 2.0 * sc.arena_radius / grid_n;
  grid_origin = -sc.arena_radius;
  // Below ~48 robots a scan over all of them costs less than maintaining the cells.
  use_grid = sc.robots > 48 && grid_n > 3;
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

int resource_at(const World& world, double px, double py, long step) {
  const std::size_t k_count = world.resources.size();
  const PlacedResource* res = world.resources.data();
  for (std::size_t k = 0; k < k_count; ++k) {
    const double dx = px - res[k].x, dy = py - res[k].y;
    if (dx * dx + dy * dy <= res[k].radius * res[k].radius)
      return step >= world.appear_step[k] ? static_cast<int>(k) : -1;  // resources never overlap
  }
  return -1;
}

namespace {

// resource_at, plus how many further steps the answer certainly holds.
// Inlined into both step loops (step and simulate_shared), as it was into the one before.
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

}  // namespace

double density_estimate(const ControllerParams& params, double e_max, int events) {
  const double ref = params.density == DensityMode::events_max ? e_max : params.c_ref;
  return std::min(1.0, static_cast<double>(events) / ref);
}

namespace {

Swarm allocate(const World& world, std::size_t n) {
  Swarm w;
  w.x.assign(n, 0.0);
  w.y.assign(n, 0.0);
  w.c.assign(n, 1.0);
  w.s.assign(n, 0.0);
  w.rc.assign(n, 1.0);
  w.rs.assign(n, 0.0);
  w.state.assign(n, State::explore);
  w.motion.assign(n, Motion::forward);
  w.motion_left.assign(n, 1);
  w.decision_left.assign(n, 0);
  w.back_left.assign(n, 0);
  w.events.assign(n, 0);
  w.quiet.assign(n, 0);
  w.ground_quiet.assign(n, 0);
  w.ground.assign(n, -1);
  w.home.assign(n, -1);
  w.leaving.assign(n, -1);
  w.contacts.assign(n * static_cast<std::size_t>(world.contact_slots), 0);
  w.contact_count.assign(world.contact_slots > 0 ? n : 0, 0);
  const auto cells = static_cast<std::size_t>(world.grid_n) * static_cast<std::size_t>(world.grid_n);
  w.cell_start.assign(cells + 1, 0);
  w.cell_cursor.assign(cells, 0);
  w.cell_items.assign(n, 0);
  w.robot_cell.assign(n, 0);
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
        w.c[i] = std::cos(h);
        w.s[i] = std::sin(h);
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

namespace {

// Proximity collisions (controller.count_range > 0): the robots within count range of robot
// i (and the wall, as index n, when it counts), each counted as one collision unless it was in
// range at robot i's previous step too. Robots at their resource only: the list of a robot in
// Explore is emptied, so that arriving counts whoever is already close. The candidates are every
// robot (scan) or the 3×3 block of cells (the cells are at least 2r + IR range + 2·max_move wide,
// so they hold everyone within count range of robot i); counted in increasing index order, so
// the count never depends on the order in which they are found.
void count_contacts(const World& world, Swarm& w, std::size_t i) {
  const std::size_t n = w.x.size();
  const auto slots = static_cast<std::size_t>(world.contact_slots);
  std::int32_t* const before = w.contacts.data() + i * slots;
  const int had = w.contact_count[i];
  std::array<std::int32_t, 64> now{};
  int count = 0;
  const double xi = w.x[i], yi = w.y[i];
  const auto consider = [&](std::size_t j) {
    const double dx = w.x[j] - xi, dy = w.y[j] - yi;
    const double d2 = dx * dx + dy * dy;
    if (j != i && d2 < world.count_reach2 && count < static_cast<int>(slots))
      now[static_cast<std::size_t>(count++)] = static_cast<std::int32_t>(j);
  };
  if (!world.use_grid) {
    for (std::size_t j = 0; j < n; ++j) consider(j);
  } else {
    const int g = world.grid_n;
    const int cellid = w.robot_cell[i];
    const int cx = cellid % g, cy = cellid / g;
    const int x0 = std::max(0, cx - 1), x1 = std::min(g - 1, cx + 1);
    for (int yy = std::max(0, cy - 1); yy <= std::min(g - 1, cy + 1); ++yy)
      for (std::int32_t k = w.cell_start[static_cast<std::size_t>(yy * g + x0)];
           k < w.cell_start[static_cast<std::size_t>(yy * g + x1 + 1)]; ++k)
        consider(static_cast<std::size_t>(w.cell_items[static_cast<std::size_t>(k)]));
    std::sort(now.begin(), now.begin() + count);
  }
  if (world.scenario.controller.count_walls && xi * xi + yi * yi > world.count_wall_reach * world.count_wall_reach &&
      count < static_cast<int>(slots))
    now[static_cast<std::size_t>(count++)] = static_cast<std::int32_t>(n);
  int fresh = 0;
  for (int k = 0; k < count; ++k)
    fresh += std::find(before, before + had, now[static_cast<std::size_t>(k)]) == before + had;
  w.events[i] += fresh;
  std::copy(now.begin(), now.begin() + count, before);
  w.contact_count[i] = static_cast<std::uint8_t>(count);
}

// One control step for every robot. `leaves(density, u)` answers a leave decision: whether a robot
// whose density estimate is `density` leaves when its uniform draw is `u` (step: u < Q(θ, ρ, D)
// of the scenario's controller; simulate_shared: the same for the rules still sharing the run).
template <class Leaves>
void step_with(const World& world, Swarm& w, Rng& rng, Leaves&& leaves) {
  const Scenario& sc = world.scenario;
  const ControllerParams& ctl = sc.controller;
  const double ground = sc.sensors.ground_offset;
  const double threshold = sc.sensors.ir_threshold;
  const double two_r = 2.0 * sc.robot.body_radius;
  const double move = world.speed * world.dt;
  const double arena_radius = sc.arena_radius;
  const double r = sc.robot.body_radius;
  const double wall_watch2 = world.wall_watch2;
  const double noise_gain = world.noise_gain;
  const std::size_t n = w.x.size();
  const long now = w.step;
  const bool count_by_proximity = world.contact_slots > 0;  // else avoidance starts are the collisions
  const bool count_walls = ctl.count_walls;
  ProximityReadings prox;

  if (world.use_grid) build_grid(world, w);

  // The hot arrays through local pointers: the int8 fields are character types, which may alias
  // anything, so without these every store to one would make the compiler reload every vector.
  double* const x = w.x.data();
  double* const y = w.y.data();
  double* const hc = w.c.data();
  double* const hs = w.s.data();
  State* const state = w.state.data();
  Motion* const motion = w.motion.data();
  std::int32_t* const motion_left = w.motion_left.data();
  std::int32_t* const quiet_left = w.quiet.data();
  std::int32_t* const ground_quiet = w.ground_quiet.data();
  std::int8_t* const ground_seen = w.ground.data();
  std::int8_t* const home = w.home.data();
  std::int8_t* const leaving = w.leaving.data();
  std::int32_t* const decision_left = w.decision_left.data();
  std::int32_t* const back_left = w.back_left.data();
  std::int32_t* const events = w.events.data();
  const double* const rot_c = w.rc.data();
  const double* const rot_s = w.rs.data();
  const double* const nx = w.nx.data();
  const double* const ny = w.ny.data();
  const double* const nd2 = w.nd2.data();

  // --- Collisions by proximity, when they are not the avoidance manoeuvres themselves: counted
  // for every robot at its resource at the start of the step, before anyone moves.
  if (count_by_proximity)
    for (std::size_t i = 0; i < n; ++i) {
      if (state[i] != State::explore) count_contacts(world, w, i);
      else w.contact_count[i] = 0;
    }

  for (std::size_t i = 0; i < n; ++i) {
    // --- Ground sensor, then the controller's state machine (paper, Materials and Methods).
    // The ground point moves at most ground_step per step, so its reading cannot change before
    // it has covered its clearance to the nearest resource edge (or a resource appears).
    int g;
    if (ground_quiet[i] > 0) {
      --ground_quiet[i];
      g = ground_seen[i];
    } else {
      std::int32_t quiet_steps = 0;
      g = ground_reading(world, x[i] + ground * hc[i], y[i] + ground * hs[i], now, quiet_steps);
      ground_seen[i] = static_cast<std::int8_t>(g);
      ground_quiet[i] = quiet_steps;
    }
    switch (state[i]) {
      case State::explore:
        if (leaving[i] >= 0 && g != leaving[i]) leaving[i] = -1;  // off the resource it left
        if (leaving[i] < 0 && g >= 0) enter_stay(world, w, i, g);
        break;
      case State::stay:
        // The 30 s window runs on the clock while the robot is at its resource, Stay and
        // BackToResource alike; a decision that falls due during BackToResource is taken on
        // the first step back in Stay.
        --decision_left[i];
        if (g != home[i]) {
          state[i] = State::back_to_resource;
          back_left[i] = world.back_steps;
          start_u_turn(world, w, i, rng);
        } else if (decision_left[i] <= 0) {
          const double density = density_estimate(ctl, world.e_max, events[i]);
          ++w.decisions;
          w.sum_events += events[i];
          w.sum_events2 += static_cast<double>(events[i]) * events[i];
          w.sum_density += density;
          if (leaves(density, rng.uniform())) {
            ++w.leaves;
            state[i] = State::explore;
            leaving[i] = home[i];
            home[i] = -1;
          } else {
            decision_left[i] = world.decision_steps;
            events[i] = 0;
          }
        }
        break;
      case State::back_to_resource:
        // "The robot performs a U-turn then keeps turning on the spot until it detects the
        // resource again" (Materials and Methods): the ground sensor is read only once the
        // U-turn is complete, so a robot that stepped off the rim always ends up facing back
        // into the resource instead of driving off along the rim.
        --decision_left[i];
        if (g == home[i] && motion[i] != Motion::u_turn) {
          state[i] = State::stay;
          start_run(world, w, i, rng);
        } else if (--back_left[i] <= 0) {
          state[i] = State::explore;
          home[i] = -1;
          start_run(world, w, i, rng);
        }
        break;
    }

    // --- Motion: straight runs check the front IR sensors and start avoidance when one fires.
    int count = 0;
    const bool quiet = quiet_left[i] > 0;  // counts time, whatever the robot is doing
    if (quiet) --quiet_left[i];
    if (motion[i] == Motion::forward) {
      // Two robots close in by at most 2·max_move per step, so a robot whose nearest neighbour
      // was d away cannot meet anyone within `interaction` for (d − interaction)/(2·max_move)
      // steps: skip the search until then (exact, not an approximation).
      if (!quiet) {
        double nearest = 0.0;
        count = gather_neighbours(world, w, i, nearest);
        const double q = std::min((nearest - world.interaction) * world.inv_close_in, 1e6);
        quiet_left[i] = q > 0.0 ? static_cast<std::int32_t>(q) : 0;  // truncation = floor for q ≥ 0
      }
      bool avoid = false;
      // Sensing is skipped only where no front reading could pass the threshold, noise
      // included: a robot at centre distance d adds at most response(d − 2r) to any sensor
      // (the sensor sits on the body edge, the aperture factor is ≤ 1, the response falls with
      // distance), the wall at most response(R − |p| − r), and noise multiplies the robots' sum
      // and the wall's reading by at most noise_gain.
      double bound = 0.0;
      for (int k = 0; k < count; ++k) bound += world.ir(std::sqrt(nd2[k]) - two_r);
      const double radius2 = x[i] * x[i] + y[i] * y[i];
      if (radius2 > wall_watch2) bound += world.ir(arena_radius - std::sqrt(radius2) - r);
      if (bound * noise_gain > threshold) {
        read_proximity(world.geometry, world.ir, x[i], y[i], hc[i], hs[i], nx, ny, count, &rng, prox, kFrontSensors);
        int best = kFrontLeft0;
        for (int k : {kFrontLeft1, kFrontRight1, kFrontRight0})
          if (prox.total(k) > prox.total(best)) best = k;
        if (prox.total(best) > threshold) {
          avoid = true;
          const auto b = static_cast<std::size_t>(best);
          const bool by_robot = prox.robots[b] >= prox.wall[b];
          if (by_robot) ++w.robot_events;
          else ++w.wall_events;
          // A collision for D, unless collisions are counted by proximity (count_contacts).
          if (!count_by_proximity && (by_robot || count_walls)) ++events[i];
          const double left = prox.total(kFrontLeft0) + prox.total(kFrontLeft1);
          const double right = prox.total(kFrontRight0) + prox.total(kFrontRight1);
          const double sign = left > right ? -1.0 : 1.0;  // obstacle on the left: turn clockwise
          const double angle = kPi * (world.avoid_lo + world.avoid_span * rng.uniform());
          start_rotation(w, i, Motion::avoid, sign * angle, world.avoid_steps);
        }
      }
      if (!avoid && --motion_left[i] <= 0) start_turn(world, w, i, rng);
    }

    if (motion[i] == Motion::forward) {
      const double ddx = move * hc[i];
      const double ddy = move * hs[i];
      const double t = sweep(world, w, count, x[i], y[i], ddx, ddy);
      x[i] += t * ddx;
      y[i] += t * ddy;
    } else {
      const double c0 = hc[i];
      hc[i] = c0 * rot_c[i] - hs[i] * rot_s[i];
      hs[i] = hs[i] * rot_c[i] + c0 * rot_s[i];
      if (motion[i] != Motion::spin && --motion_left[i] <= 0) {
        if (motion[i] == Motion::u_turn) {
          motion[i] = Motion::spin;  // keep turning the same way until the resource shows
          motion_left[i] = -1;
        } else {
          start_run(world, w, i, rng);
        }
      }
    }
  }
  ++w.step;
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

namespace {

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
    poses.push_back({t, static_cast<int>(i), w.x[i], w.y[i], std::atan2(w.s[i], w.c[i]), w.state[i]});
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
  for (std::size_t i = 0; i < w.state.size(); ++i)
    if (w.state[i] == State::stay && w.decision_left[i] <= 1) return true;
  return false;
}

}  // namespace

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
