// swarmtune landscape: the fitness on a (θ, log10 ρ) grid, every point on the same trials
// (round 0 under the protocol's common random numbers, so differences between points are not
// differences between trial draws), in parallel batches, resumable.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/commands/commands.h"
#include "experiments/commands/common.h"
#include "experiments/commands/landscape_shard.h"
#include "fitness/evaluator.h"
#include "ga/landscape.h"
#include "ga/space.h"
#include "sim/io.h"

namespace swarmtune::cli {
namespace {

struct LandscapeOptions {
  ProtocolFlags common;
  std::string theta = "0:1:21";
  std::string log_rho = "0:9:37";
  std::string out;
  int batch = 37;                  // grid points per batch: one θ row of the paper grid
  std::string shard;               // "I/N": only this share of the grid (landscape_shard.h)
  std::vector<std::string> merge;  // shard files to join into --out instead of evaluating
  std::string slice;               // "X=A:B:N,Y=A:B:N": a 2-D slice along two named parameters
};

// --slice X=A:B:N,Y=A:B:N over two parameters of the space (gene units: log10 under a log
// scale; rho's gene is log10 rho), each within its range.
struct Slice {
  std::size_t x = 0, y = 1;  // gene indices
  ga::GridAxis x_axis, y_axis;
};

Slice parse_slice(const std::string& text, const ga::GaConfig& space) {
  const std::vector<std::string> names = ga::parameter_names(space);
  const std::vector<ga::Parameter> parameters = ga::parameters(space);
  std::string all;
  for (const std::string& n : names) all += (all.empty() ? "" : ", ") + n;
  const std::size_t comma = text.find(',');
  if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos)
    throw std::invalid_argument(
        fmt::format("--slice = \"{}\": expected two axes X=FROM:TO:POINTS,Y=FROM:TO:POINTS "
                    "over the space's parameters ({})",
                    text, all));
  Slice slice;
  for (int k = 0; k < 2; ++k) {
    const std::string item = k == 0 ? text.substr(0, comma) : text.substr(comma + 1);
    const std::size_t eq = item.find('=');
    const std::string name = item.substr(0, eq);
    const auto at = std::find(names.begin(), names.end(), name);
    if (eq == std::string::npos || at == names.end())
      throw std::invalid_argument(
          fmt::format("--slice {}: '{}' is not a parameter of the space ({})", item, name, all));
    const auto index = static_cast<std::size_t>(at - names.begin());
    const ga::GridAxis axis = ga::parse_axis(item.substr(eq + 1), "--slice " + name);
    const ga::Parameter& p = parameters[index];
    if (axis.from < p.gene_lo() || axis.to > p.gene_hi())
      throw std::invalid_argument(fmt::format("--slice {}: {}:{} must lie in {}'s gene range [{}, {}]{}", item,
                                              axis.from, axis.to, name, p.gene_lo(), p.gene_hi(),
                                              p.scale == ga::Scale::log10 ? " (log10 of the value)" : ""));
    (k == 0 ? slice.x : slice.y) = index;
    (k == 0 ? slice.x_axis : slice.y_axis) = axis;
  }
  if (slice.x == slice.y)
    throw std::invalid_argument(fmt::format("--slice = \"{}\": the two axes must be different parameters", text));
  return slice;
}

// The CSV column of gene `index` (θ, log10 ρ, then the further parameters after rho) and how a
// grid value (gene) reads there.
std::pair<std::size_t, std::function<double(double)>> slice_column(std::size_t index, const ga::GaConfig& space) {
  if (index < 2) return {2 + index, {}};
  const ga::Parameter p = space.declared[index - 2];
  return {3 + index, [p](double gene) { return p.value(gene); }};
}

// --merge: the shards' rows, in grid order, as the unsharded run writes them.
void merge_landscape(const LandscapeOptions& o, const nlohmann::json& meta, const std::string& header,
                     const ga::GridAxis& theta, const ga::GridAxis& log_rho) {
  const int theta_points = theta.points, log_rho_points = log_rho.points;
  const MergedRows merged = merge_shards(o.merge, meta, header, theta, log_rho);
  std::string rows;
  int missing = 0;
  std::string first_missing;
  for (int i = 0; i < theta_points; ++i)
    for (int j = 0; j < log_rho_points; ++j) {
      const auto at = merged.rows.find({i, j});
      if (at != merged.rows.end()) rows += at->second;
      else if (missing++ == 0) first_missing = fmt::format("(i = {}, j = {})", i, j);
    }
  if (missing > 0)
    throw std::runtime_error(
        fmt::format("--merge: {} of {} grid points are in none of the {} files, "
                    "first {}; finish their shards first",
                    missing, theta_points * log_rho_points, o.merge.size(), first_missing));
  nlohmann::json state = meta;
  state["wall_s"] = merged.wall_s;
  state["simulations"] = merged.simulations;
  sim::write_file_atomic(o.out + ".meta.json", state.dump(2) + "\n");
  sim::write_file_atomic(o.out, header + rows);
  std::cout << fmt::format("{} points from {} files in {}\n", theta_points * log_rho_points, o.merge.size(), o.out);
}

void run_landscape(const LandscapeOptions& o, bool axis_flags_given) {
  sim::require_output_file(o.out, "--out");
  for (std::size_t k = 0; k < o.merge.size(); ++k) {
    if (o.merge[k] == o.out)
      throw std::invalid_argument(
          fmt::format("--merge {}: is also --out; the merged file must be another", o.merge[k]));
    for (std::size_t m = 0; m < k; ++m)
      if (o.merge[m] == o.merge[k])
        throw std::invalid_argument(
            fmt::format("--merge: {} is given twice (items {} and {}); each shard once", o.merge[k], m + 1, k + 1));
  }
  const fitness::Protocol protocol = resolve_protocol(o.common);
  // An N-dimensional space (the protocol's [[parameters]]): by default the grid is its (θ, log10 ρ)
  // slice, every further parameter held at its default; --slice puts the two axes on any two.
  const ga::GaConfig space = resolve_space(o.common);
  std::optional<Slice> slice;
  if (!o.slice.empty()) {
    if (axis_flags_given) throw std::invalid_argument("--slice and --theta/--log10-rho: give one of them");
    if (!o.shard.empty() || !o.merge.empty())
      throw std::invalid_argument("--slice with --shard or --merge is not supported yet");
    slice = parse_slice(o.slice, space);
  }
  std::vector<fitness::Setting> fixed;
  for (const ga::Parameter& p : space.declared)
    fixed.push_back({p.name, p.type == ga::ParameterType::integer ? std::round(p.start_value()) : p.start_value()});
  const ga::GridAxis theta = slice ? slice->x_axis : ga::parse_axis(o.theta, "--theta");
  const ga::GridAxis log_rho = slice ? slice->y_axis : ga::parse_axis(o.log_rho, "--log10-rho");
  if (!slice) {
    check_flag("--theta", theta.from, 0.0, 1.0, "θ range");
    check_flag("--theta", theta.to, 0.0, 1.0, "θ range");
    check_flag("--log10-rho", log_rho.from, -300.0, 300.0, "log10 ρ range");
    check_flag("--log10-rho", log_rho.to, -300.0, 300.0, "log10 ρ range");
  }
  ga::LandscapeColumns columns;
  columns.duration = 0.0;
  for (const fitness::Variant& v : protocol.variants)
    columns.duration = std::max(columns.duration, v.scenario.duration);
  if (slice) {
    std::tie(columns.x, columns.x_value) = slice_column(slice->x, space);
    std::tie(columns.y, columns.y_value) = slice_column(slice->y, space);
  }
  // Grid point (i, j) under --slice: every parameter at its default (exactly: θ = 1, ρ = 600 and
  // the declared defaults), the two axes' genes decoded by their parameters.
  const std::vector<ga::Parameter> params = ga::parameters(space);
  const auto candidate_at = [&](int i, int j) {
    fitness::Candidate c{params[0].start_value(), params[1].start_value(), fixed};
    const auto set = [&](std::size_t index, double gene) {
      if (index == 0) c.theta = gene;
      else if (index == 1) c.rho = params[1].value(gene);
      else c.extra[index - 2].value = params[index].value(gene);
    };
    set(slice->x, theta.value(i));
    set(slice->y, log_rho.value(j));
    return c;
  };
  // The log10_rho column of (i, j): the grid's value where ρ is an axis.
  const auto rho_gene_at = [&](int i, int j) {
    if (!slice) return log_rho.value(j);
    if (slice->x == 1) return theta.value(i);
    if (slice->y == 1) return log_rho.value(j);
    return params[1].gene(params[1].start_value());
  };
  check_int_flag("--batch", o.batch, 1, 1'000'000, "grid points per batch");

  if (static_cast<long>(theta.points) * log_rho.points > ga::kMaxGridPoints)
    throw std::invalid_argument(fmt::format("{}: a {} × {} grid has {} points: at most {}",
                                            slice ? "--slice" : "--theta, --log10-rho", theta.points, log_rho.points,
                                            static_cast<long>(theta.points) * log_rho.points, ga::kMaxGridPoints));

  // The run's identity; a resumed file must have been made by the same one.
  nlohmann::json meta = {{"protocol", fitness::protocol_to_toml(protocol)},
                         {"seed", o.common.seed},
                         {"engine", o.common.engine},
                         {"theta", o.theta},
                         {"log_rho", o.log_rho},
                         {"round", 0},
                         {"stream", "trial"}};
  if (!fixed.empty() || slice) {  // only then, so a (θ, ρ) landscape's meta file keeps its bytes
    nlohmann::json held = nlohmann::json::object();
    if (slice) {
      meta["slice"] = o.slice;
      meta.erase("theta");  // the unused flags' defaults are no part of a slice's identity
      meta.erase("log_rho");
      if (slice->x != 0 && slice->y != 0) held["theta"] = params[0].start_value();
      if (slice->x != 1 && slice->y != 1) held["rho"] = params[1].start_value();
    }
    for (std::size_t k = 0; k < fixed.size(); ++k)
      if (!slice || (slice->x != k + 2 && slice->y != k + 2)) held[fixed[k].key] = fixed[k].value;
    meta["fixed"] = held;
  }
  const std::string meta_path = o.out + ".meta.json";
  std::vector<std::string> extra_names;
  for (const ga::Parameter& p : space.declared) extra_names.push_back(p.name);
  const std::string header = ga::landscape_header(protocol, extra_names);
  // Two processes never append to one landscape.
  if (const auto parent = std::filesystem::path(o.out).parent_path(); !parent.empty())
    std::filesystem::create_directories(parent);
  // Beside the user's own file: removed with the lock, on every exit path (a refusal included).
  const sim::FileLock lock(o.out + ".lock", fmt::format("another swarmtune landscape is writing {}", o.out),
                           sim::FileLock::Release::remove_file);
  if (!o.merge.empty()) {
    if (!o.shard.empty()) throw std::invalid_argument("--shard and --merge: give one of them");
    return merge_landscape(o, meta, header, theta, log_rho);
  }
  const Shard shard = o.shard.empty() ? Shard{} : parse_shard(o.shard);
  if (shard.count > 1 && !protocol.common_random_numbers)
    throw std::invalid_argument(
        fmt::format("--shard = \"{}\": needs a protocol with common_random_numbers = true; without it a "
                    "point's trials depend on its place in a batch, so shards would not merge into the "
                    "unsharded landscape",
                    o.shard));
  if (shard.count > 1) meta["shard"] = shard.text();
  ga::LandscapeFile existing;
  double previous_wall = 0.0;  // s, earlier sessions of this landscape
  long previous_simulations = 0;
  if (std::filesystem::exists(o.out)) {
    if (!std::filesystem::exists(meta_path))
      throw std::runtime_error(fmt::format("{} exists without {}; cannot tell how it was made", o.out, meta_path));
    const ga::LandscapeMeta stored = ga::parse_landscape_meta(sim::read_file(meta_path), meta_path);
    if (!ga::same_landscape(stored.identity, meta))
      throw std::runtime_error(
          fmt::format("{} was made with another protocol, seed, engine or grid ({}); use another --out or "
                      "delete it",
                      o.out, meta_path));
    existing = ga::read_landscape(o.out, header, theta, log_rho, columns);
    previous_wall = stored.wall_s;
    // From the rows, not the meta: the meta is written before the rows, so after a kill between
    // the two it counts a batch whose rows are gone and which this run evaluates again.
    previous_simulations = existing.simulations;
  }

  struct Point {
    int i, j;
    double log10_rho;
  };
  std::vector<Point> todo;
  for (int i = 0; i < theta.points; ++i)
    for (int j = 0; j < log_rho.points; ++j)
      if (shard.holds(i, j, log_rho.points) && !existing.done.contains({i, j}))
        todo.push_back({i, j, rho_gene_at(i, j)});
  int total = 0;  // points of this shard (the whole grid unsharded)
  for (int i = 0; i < theta.points; ++i)
    for (int j = 0; j < log_rho.points; ++j) total += shard.holds(i, j, log_rho.points) ? 1 : 0;
  std::cerr << fmt::format(
      "landscape: {} × {} grid, {} simulations per point, {} of {} points to "
      "evaluate, engine {}, seed {}, into {}\n",
      theta.points, log_rho.points, fitness::total_trials(protocol), todo.size(), total, o.common.engine, o.common.seed,
      o.out);

  fitness::Evaluator evaluator(make_engine(o.common.engine), protocol, evaluator_options(o.common));
  std::string rows = existing.rows;
  nlohmann::json state = meta;
  const double wall = previous_wall;
  long simulations = previous_simulations;
  const auto started = std::chrono::steady_clock::now();
  double session = 0.0;
  for (std::size_t first = 0; first < todo.size(); first += static_cast<std::size_t>(o.batch)) {
    const std::size_t last = std::min(todo.size(), first + static_cast<std::size_t>(o.batch));
    std::vector<fitness::Candidate> candidates;
    for (std::size_t k = first; k < last; ++k)
      candidates.push_back(slice
                               ? candidate_at(todo[k].i, todo[k].j)
                               : fitness::Candidate{theta.value(todo[k].i), std::pow(10.0, todo[k].log10_rho), fixed});
    // Round 0 for every point: common random numbers across the grid.
    const std::vector<fitness::Evaluation> results = evaluator.evaluate(candidates, 0);
    for (std::size_t k = first; k < last; ++k) {
      rows += ga::landscape_row(todo[k].i, todo[k].j, todo[k].log10_rho, results[k - first]);
      simulations += results[k - first].simulations;
    }
    session = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    state["wall_s"] = wall + session;
    state["simulations"] = simulations;
    // Meta first, then the rows: a crash between them leaves a meta that still matches.
    sim::write_file_atomic(meta_path, ga::landscape_meta_text(state));
    sim::write_file_atomic(o.out, header + rows);
    std::cerr << fmt::format("  {}/{} points, {:.0f} s\n",
                             total - static_cast<long>(todo.size()) + static_cast<long>(last), total, session);
  }
  std::cout << fmt::format("{} points in {}; {} simulations this session in {:.1f} s\n", total, o.out,
                           static_cast<long>(todo.size()) * fitness::total_trials(protocol), session);
}

}  // namespace

void add_landscape(CLI::App& app) {
  auto options = std::make_shared<LandscapeOptions>();
  CLI::App* cmd = app.add_subcommand("landscape", "the fitness on a (theta, log10 rho) grid; CSV, resumable");
  add_protocol_flags(*cmd, options->common);
  cmd->add_option("--theta", options->theta, "FROM:TO:POINTS over theta (default 0:1:21)");
  cmd->add_option("--log10-rho,--log-rho", options->log_rho,
                  "FROM:TO:POINTS over log10 rho (default 0:9:37; --log-rho: the older spelling)");
  cmd->add_option("--out", options->out,
                  "landscape.csv (plus landscape.csv.meta.json); an "
                  "existing file is resumed")
      ->required();
  cmd->add_option("--batch", options->batch, "grid points per parallel batch and write (default 37)");
  cmd->add_option("--shard", options->shard,
                  "I/N: evaluate only shard I of N (every N-th point), "
                  "e.g. one task of a job array; join the shards with --merge");
  cmd->add_option("--merge", options->merge,
                  "shard files (from --shard) to join into --out, in "
                  "the unsharded run's order; same protocol, seed, engine and grid flags");
  cmd->add_option("--slice", options->slice,
                  "X=FROM:TO:POINTS,Y=FROM:TO:POINTS: a 2-D slice along two parameters of the protocol's "
                  "space (gene units: log10 under a log scale), the others at their defaults; instead of "
                  "--theta and --log10-rho");
  cmd->callback(
      [options, cmd] { run_landscape(*options, cmd->count("--theta") > 0 || cmd->count("--log10-rho") > 0); });
}

}  // namespace swarmtune::cli
