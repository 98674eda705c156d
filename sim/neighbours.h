#pragma once
// Who is near whom, for one control step: the cell lists (built once by a counting sort, then
// kept up to date robot by robot), the neighbours within interaction range of a robot, the swept disc that stops a
// forward move at first contact, and collisions counted by proximity. Internal to the
// simulator (sim/step.cpp); the functions the step calls per robot are forced inline, since the
// step loop is instantiated twice (step and simulate_shared) and a call per robot-step costs.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "sim/world.h"

namespace swarmtune::sim::detail {

// Steps during which no robot now at least `distance` away (centre to centre) can come within
// `reach` of this one: two robots close in by at most 2·max_move per step. `margin` steps fewer
// where rounding could matter. The neighbour gather and the proximity count both skip by it.
inline std::int32_t steps_out_of_reach(const World& world, double distance, double reach, double margin) {
  const double q = std::min((distance - reach) * world.inv_close_in - margin, 1e6);
  return q > 0.0 ? static_cast<std::int32_t>(q) : 0;  // truncation = floor for q ≥ 0
}

// The cell of point (x, y): the grid is row-major, clamped at its edges.
[[gnu::always_inline]] inline std::int32_t cell_of(const World& world, double inv_cell, double x, double y) {
  const int g = world.grid_n;
  const int cx = std::clamp(static_cast<int>((x - world.grid_origin) * inv_cell), 0, g - 1);
  const int cy = std::clamp(static_cast<int>((y - world.grid_origin) * inv_cell), 0, g - 1);
  return cy * g + cx;
}

// How far point (x, y) of cell (cx, cy) is from the edges of the 3×3 block of cells around it: a
// robot binned outside the block is at least this far away. A side with no cells beyond it
// bounds nothing.
[[gnu::always_inline]] inline double distance_outside_block(const World& world, int cx, int cy, double x, double y) {
  const int g = world.grid_n;
  const double inf = std::numeric_limits<double>::infinity();
  const double left = world.grid_origin + (cx - 1) * world.cell;
  const double bottom = world.grid_origin + (cy - 1) * world.cell;
  return std::min({cx >= 2 ? x - left : inf, cx + 2 < g ? left + 3.0 * world.cell - x : inf, cy >= 2 ? y - bottom : inf,
                   cy + 2 < g ? bottom + 3.0 * world.cell - y : inf});
}

// Cell of every robot and the robots of every cell, from the positions at the start of the step,
// by a counting sort: cell c holds cell_items[cell_start[c], cell_start[c + 1]), in increasing
// robot order.
inline void build_grid(const World& world, Swarm& w) {
  const std::size_t n = w.x.size();
  const double inv = 1.0 / world.cell;
  std::int32_t* __restrict start = w.cell_start.data();
  std::int32_t* __restrict cursor = w.cell_cursor.data();
  std::int32_t* __restrict items = w.cell_items.data();
  std::int32_t* __restrict robot_cell = w.robot_cell.data();
  const std::size_t cells = w.cell_cursor.size();
  std::fill(start, start + cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t cellid = cell_of(world, inv, w.x[i], w.y[i]);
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
  w.grid_ready = true;
}

// Robot r from cell a to cell b, keeping the layout build_grid makes: the items between the two
// cells shift by one slot, the starts between them by one, and r goes into b at its place in
// robot order. A move to a neighbouring cell touches a few entries (one row of starts for a move
// across rows), where a rebuild touches every cell.
inline void move_between_cells(Swarm& w, std::int32_t r, std::int32_t a, std::int32_t b) {
  std::int32_t* __restrict start = w.cell_start.data();
  std::int32_t* __restrict items = w.cell_items.data();
  std::int32_t pos = start[a];
  while (items[pos] != r) ++pos;
  if (a < b) {
    const std::int32_t end = start[b];  // the slot before it is free once everything shifts down
    for (std::int32_t k = pos; k + 1 < end; ++k) items[k] = items[k + 1];
    for (std::int32_t c = a + 1; c <= b; ++c) --start[c];
    std::int32_t q = end - 1;
    for (; q + 1 < start[b + 1] && items[q + 1] < r; ++q) items[q] = items[q + 1];
    items[q] = r;
  } else {
    const std::int32_t end = start[b + 1];  // the slot there is free once everything shifts up
    for (std::int32_t k = pos; k > end; --k) items[k] = items[k - 1];
    for (std::int32_t c = b + 1; c <= a; ++c) ++start[c];
    std::int32_t q = end;
    for (; q > start[b] && items[q - 1] > r; --q) items[q] = items[q - 1];
    items[q] = r;
  }
}

// The cells from the positions at the start of the step, as build_grid would make them: built
// once, then only the robots that changed cell since the last step are moved (a robot moves at
// most max_move a step, far less than a cell, so few do).
[[gnu::noinline]] inline void update_grid(const World& world, Swarm& w) {
  if (!w.grid_ready) {
    build_grid(world, w);
    return;
  }
  const double inv = 1.0 / world.cell;
  const std::size_t n = w.x.size();
  const auto update = [&](std::size_t i) {
    const std::int32_t cellid = cell_of(world, inv, w.x[i], w.y[i]);
    if (cellid == w.robot_cell[i]) return;
    move_between_cells(w, static_cast<std::int32_t>(i), w.robot_cell[i], cellid);
    w.robot_cell[i] = cellid;
  };
  std::size_t i = 0;
#if defined(__SSE2__)
  // Two robots per instruction, to find the pairs where neither changed cell (most of them). The
  // clamp is taken on the scaled coordinate before truncation: for finite values that gives
  // cell_of's cell exactly (truncating v in [0, g - 1] is the same either way; below 0 both give
  // 0, from g - 1 on both give g - 1), and the cell index cy·g + cx is exact in a double.
  const double* __restrict px = w.x.data();
  const double* __restrict py = w.y.data();
  const std::int32_t* __restrict robot_cell = w.robot_cell.data();
  const __m128d origin = _mm_set1_pd(world.grid_origin), vinv = _mm_set1_pd(inv), zero = _mm_setzero_pd();
  const __m128d last = _mm_set1_pd(world.grid_n - 1.0), side = _mm_set1_pd(world.grid_n);
  for (; i + 2 <= n; i += 2) {
    const __m128d fx = _mm_min_pd(_mm_max_pd(_mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(px + i), origin), vinv), zero), last);
    const __m128d fy = _mm_min_pd(_mm_max_pd(_mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(py + i), origin), vinv), zero), last);
    const __m128d cx = _mm_cvtepi32_pd(_mm_cvttpd_epi32(fx)), cy = _mm_cvtepi32_pd(_mm_cvttpd_epi32(fy));
    const __m128i cells = _mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(cy, side), cx));
    const __m128i held = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(robot_cell + i));
    if ((_mm_movemask_epi8(_mm_cmpeq_epi32(cells, held)) & 0xFF) == 0xFF) continue;
    update(i);
    update(i + 1);
  }
#endif
  for (; i < n; ++i) update(i);
}

#if defined(__SSE2__)
// Two robots per instruction, for a scan over the whole group from robot i at (x, y): the
// squared distances of robots j and j + 1 (stored at d2s + j with kStore), the running minimum
// over the others (d2 = 0 only for robot i itself, since hard discs never coincide; min is exact
// in any order: no NaNs, no ties it could break differently), and from scan() a 2-bit mask of
// those within `reach2`, bit 0 for robot j.
struct PairScan {
  __m128d x, y, reach2, zero, inf, nearest;
  PairScan(double xi, double yi, double reach2_)
      : x(_mm_set1_pd(xi)),
        y(_mm_set1_pd(yi)),
        reach2(_mm_set1_pd(reach2_)),
        zero(_mm_setzero_pd()),
        inf(_mm_set1_pd(std::numeric_limits<double>::infinity())),
        nearest(inf) {}
  template <bool kStore>
  [[gnu::always_inline]] int scan(const double* __restrict px, const double* __restrict py, std::size_t j,
                                  double* __restrict d2s) {
    const __m128d dx = _mm_sub_pd(_mm_loadu_pd(px + j), x);
    const __m128d dy = _mm_sub_pd(_mm_loadu_pd(py + j), y);
    const __m128d d2 = _mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy));
    if constexpr (kStore) _mm_storeu_pd(d2s + j, d2);
    const __m128d other = _mm_cmpgt_pd(d2, zero);
    nearest = _mm_min_pd(nearest, _mm_or_pd(_mm_and_pd(other, d2), _mm_andnot_pd(other, inf)));
    return _mm_movemask_pd(_mm_and_pd(other, _mm_cmplt_pd(d2, reach2)));
  }
  double nearest2() const { return std::min(_mm_cvtsd_f64(nearest), _mm_cvtsd_f64(_mm_unpackhi_pd(nearest, nearest))); }
};
#endif

// f(j) for every robot j binned in the block of cells around robot i's cell, kHalf cells to each
// side (3×3 for 1, 5×5 for 2), robot i included. The block's cells of one row are contiguous in
// row-major order, and so are their robots in cell_items: one range per row, in the same order
// as cell by cell.
template <int kHalf = 1, class F>
[[gnu::always_inline]] inline void for_each_in_block(const World& world, const Swarm& w, std::size_t i, F&& f) {
  const int g = world.grid_n;
  const int cellid = w.robot_cell[i];
  const int cx = cellid % g, cy = cellid / g;
  const int x0 = std::max(0, cx - kHalf), x1 = std::min(g - 1, cx + kHalf);
  const std::int32_t* __restrict start = w.cell_start.data();
  const std::int32_t* __restrict items = w.cell_items.data();
  for (int yy = std::max(0, cy - kHalf); yy <= std::min(g - 1, cy + kHalf); ++yy) {
    const std::int32_t end = start[yy * g + x1 + 1];
    for (std::int32_t k = start[yy * g + x0]; k < end; ++k) f(static_cast<std::size_t>(items[k]));
  }
}

// Robot i's neighbour list (world.use_lists, on the cells only): everyone now within list_reach
// of it, from the 5×5 block of cells around its cell (World's constructor sizes the reach so that
// the block holds them all). On the scan of a group of 10, lists cost CPU time
// (results/history/PERFORMANCE.md).
[[gnu::noinline]] inline void build_list(const World& world, Swarm& w, std::size_t i) {
  const double* __restrict px = w.x.data();
  const double* __restrict py = w.y.data();
  const double xi = px[i], yi = py[i], reach2 = world.list_reach2;
  const auto slots = static_cast<std::size_t>(world.list_slots);
  std::int32_t* __restrict list = w.list.data() + i * slots;
  std::size_t size = 0;
  for_each_in_block<2>(world, w, i, [&](std::size_t j) {
    const double dx = px[j] - xi, dy = py[j] - yi;
    // Written always and kept by advancing the size (branch-free: which robots are in reach is
    // data the branch predictor cannot learn). The last slot is never kept, so the write stays
    // inside the list; the area bound leaves it spare.
    list[size] = static_cast<std::int32_t>(j);
    size += (j != i) & (dx * dx + dy * dy < reach2) & (size + 1 < slots);
  });
  w.list_size[i] = static_cast<std::int32_t>(size);
  w.list_built[i] = w.step;
}

// Whether robot i's list still holds everyone who can be within interaction of it, and its entries.
inline bool list_fresh(const World& world, const Swarm& w, std::size_t i) {
  return w.step - w.list_built[i] <= world.list_steps;
}
inline const std::int32_t* listed(const World& world, const Swarm& w, std::size_t i) {
  return w.list.data() + i * static_cast<std::size_t>(world.list_slots);
}

// The robots of robot i's list (built again first when it is too old), as f(j): everyone within
// interaction of robot i is among them. Returns a lower bound on the distance of everyone else,
// who was at least list_reach away when it was built and has closed in by at most 2·max_move a
// step since.
template <class F>
[[gnu::always_inline]] inline double for_each_listed(const World& world, Swarm& w, std::size_t i, F&& f) {
  if (!list_fresh(world, w, i)) build_list(world, w, i);
  const std::int32_t* __restrict list = listed(world, w, i);
  const std::int32_t size = w.list_size[i];
  for (std::int32_t k = 0; k < size; ++k) f(static_cast<std::size_t>(list[k]));
  return world.list_reach - 2.0 * world.max_move * static_cast<double>(w.step - w.list_built[i]);
}

// Robots within `world.interaction` of robot i (their current positions), into w.nx / w.ny, in
// increasing index order (scan) or block order (cells): the order in which their readings are
// summed. Also reports a lower bound on the distance to the nearest other robot anywhere.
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
    // Two robots per instruction (PairScan); the mask's bits keep the two indices in increasing
    // order, branch-free.
    PairScan pairs(xi, yi, reach2);
    for (; j + 2 <= n; j += 2) {
      const int mask = pairs.scan<true>(px, py, j, d2s);
      kept[count] = static_cast<std::int32_t>(j);
      count += mask & 1;
      kept[count] = static_cast<std::int32_t>(j + 1);
      count += mask >> 1;
    }
    nearest2 = pairs.nearest2();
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
  } else if (world.use_lists) {
    // The list's robots within reach, in the order the block of cells gives them (by cell, and by
    // index within a cell), by insertion: there are a few.
    std::int32_t* __restrict kept = w.kept.data();
    const std::int32_t* __restrict robot_cell = w.robot_cell.data();
    const double rest = for_each_listed(world, w, i, [&](std::size_t j) {
      const double dx = px[j] - xi, dy = py[j] - yi;
      const double d2 = dx * dx + dy * dy;
      nearest2 = std::min(nearest2, d2);
      kept[count] = static_cast<std::int32_t>(j);  // kept by advancing the count: branch-free
      count += d2 < reach2 ? 1 : 0;
    });
    const auto key = [&](std::int32_t r) { return std::pair(robot_cell[r], r); };
    for (int m = 1; m < count; ++m) {
      const std::int32_t r = kept[m];
      int k = m;
      for (; k > 0 && key(kept[k - 1]) > key(r); --k) kept[k] = kept[k - 1];
      kept[k] = r;
    }
    for (int k = 0; k < count; ++k) {
      const auto j = static_cast<std::size_t>(kept[k]);
      const double dx = px[j] - xi, dy = py[j] - yi;
      nx[k] = px[j];
      ny[k] = py[j];
      nd2[k] = dx * dx + dy * dy;
    }
    nearest2 = std::min(nearest2, rest * rest);
  } else {
    for_each_in_block(world, w, i, [&](std::size_t j) {
      const double dx = px[j] - xi, dy = py[j] - yi;
      const double d2 = dx * dx + dy * dy;
      nx[count] = px[j];
      ny[count] = py[j];
      nd2[count] = d2;
      const bool other = d2 > 0.0;
      count += (other & (d2 < reach2)) ? 1 : 0;
      nearest2 = other && d2 < nearest2 ? d2 : nearest2;
    });
    const int cx = w.robot_cell[i] % world.grid_n, cy = w.robot_cell[i] / world.grid_n;
    // A robot outside the 3×3 block started this step beyond one of the block's edges (cells are
    // binned from start-of-step positions, robot i has not moved yet) and has moved at most
    // max_move since.
    const double outside = std::max(0.0, distance_outside_block(world, cx, cy, xi, yi) - world.max_move);
    nearest2 = std::min(nearest2, outside * outside);
  }
  nearest = std::sqrt(nearest2);
  return count;
}

// Largest t in [0, 1] such that the disc moving from p by t·d touches neither the discs at
// (nx, ny) (centre distance ≥ 2r) nor the wall (|p + t·d| ≤ R − r). Each constraint is the
// smaller root of a quadratic in t; a pair already moving apart (b ≥ 0) constrains nothing.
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

// Proximity collisions (controller.count_range > 0): the robots within count range of robot
// i (and the wall, as index n, when it counts), each counted as one collision unless it was in
// range at robot i's previous step too. Robots at their resource only: the list of a robot in
// Explore is emptied, so that arriving counts whoever is already close. The candidates are every
// robot (scan) or the 3×3 block of cells (the cells are at least 2r + IR range + 2·max_move wide,
// so they hold everyone within count range of robot i). The list is a set: the count asks only
// whether each robot now in range was in it, so its order (index order from the scan, block order
// from the cells) never matters, and the cells' list is not sorted. Its `contact_slots` room is
// an area bound on the hard discs that fit in range, which the cap below never reaches.
inline void count_contacts(const World& world, Swarm& w, std::size_t i) {
  const std::size_t n = w.x.size();
  const auto slots = static_cast<std::size_t>(world.contact_slots);
  std::int32_t* const before = w.contacts.data() + i * slots;
  const int had = w.contact_count[i];
  std::array<std::int32_t, 64> now;  // only the first `count` are read: no need to clear it
  int count = 0;
  const double xi = w.x[i], yi = w.y[i];
  if (!world.use_grid) {
    const double* __restrict px = w.x.data();
    const double* __restrict py = w.y.data();
    const double reach2 = world.count_reach2;
    double nearest2 = std::numeric_limits<double>::infinity();
    std::size_t j = 0;
#if defined(__SSE2__)
    // Two robots per instruction (PairScan); the few in range kept in increasing index order.
    PairScan pairs(xi, yi, reach2);
    for (; j + 2 <= n; j += 2) {
      const int mask = pairs.scan<false>(px, py, j, nullptr);
      if (mask == 0) continue;
      if ((mask & 1) != 0 && count < static_cast<int>(slots))
        now[static_cast<std::size_t>(count++)] = static_cast<std::int32_t>(j);
      if ((mask & 2) != 0 && count < static_cast<int>(slots))
        now[static_cast<std::size_t>(count++)] = static_cast<std::int32_t>(j + 1);
    }
    nearest2 = pairs.nearest2();
#endif
    for (; j < n; ++j) {
      const double dx = px[j] - xi, dy = py[j] - yi;
      const double d2 = dx * dx + dy * dy;
      if (j == i) continue;
      nearest2 = std::min(nearest2, d2);
      if (d2 < reach2 && count < static_cast<int>(slots))
        now[static_cast<std::size_t>(count++)] = static_cast<std::int32_t>(j);
    }
    // Nobody in range (and the wall not counted): two robots close in by at most 2·max_move per
    // step, so nobody can come within count range for (d − reach)/(2·max_move) steps, one less
    // against rounding; count_collisions skips robot i until then (exact: its list stays empty).
    if (count == 0 && !world.scenario.controller.count_walls) {
      w.count_quiet[i] = steps_out_of_reach(world, std::sqrt(nearest2), std::sqrt(world.count_reach2), 1.0);
    }
  } else {
    const double* __restrict px = w.x.data();
    const double* __restrict py = w.y.data();
    const double reach2 = world.count_reach2;
    // Written always and kept by advancing the count, branch-free; the last slot is never kept by
    // a robot (the area bound leaves it spare), so the write stays inside `now`.
    const auto add = [&](std::size_t j) {
      const double dx = px[j] - xi, dy = py[j] - yi;
      const double d2 = dx * dx + dy * dy;
      now[static_cast<std::size_t>(count)] = static_cast<std::int32_t>(j);
      count += (j != i) & (d2 < reach2) & (count + 1 < static_cast<int>(slots));
    };
    // A list built in an earlier step holds everyone within count range: they were within
    // list_reach when it was built, less at most 2·max_move per step since, which stays at least
    // interaction ≥ the count range (world.count_by_list). An older list is not built here.
    if (world.count_by_list && list_fresh(world, w, i)) {
      const std::int32_t* __restrict list = listed(world, w, i);
      for (std::int32_t k = 0; k < w.list_size[i]; ++k) add(static_cast<std::size_t>(list[k]));
    } else {
      for_each_in_block(world, w, i, add);
    }
    // No skip here: on the cells, tracking the nearest robot for it cost more than the 17 % of
    // counts it saved at 100 robots (results/history/PERFORMANCE.md).
  }
  if (world.scenario.controller.count_walls && xi * xi + yi * yi > world.count_wall_reach * world.count_wall_reach &&
      count < static_cast<int>(slots))
    now[static_cast<std::size_t>(count++)] = static_cast<std::int32_t>(n);
  int fresh = 0;
  for (int k = 0; k < count; ++k)
    fresh += std::find(before, before + had, now[static_cast<std::size_t>(k)]) == before + had;
  w.robot[i].events += fresh;
  for (int k = 0; k < count; ++k) before[k] = now[static_cast<std::size_t>(k)];  // a few: no memmove call
  w.contact_count[i] = static_cast<std::uint8_t>(count);
}

}  // namespace swarmtune::sim::detail
