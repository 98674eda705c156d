// `swarmtune model ...`: the mean-field model of equation 2 without a scenario file.
//   model ode           expected occupancy trace (t,outside,r0,r1,...) from the adaptive RK45
//   model ssa           one Gillespie run of the same model, same columns, whole individuals
//   model fixed-points  every fixed point with its Jacobian eigenvalues and stability
//   model fig1          Figure 1's sweep (SSA) and the bifurcation data (fixed points) as CSV

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/commands/commands.h"
#include "sim/capacity.h"
#include "experiments/commands/common.h"
#include "sim/io.h"
#include "sim/model/figure1.h"
#include "sim/model/fixed_points.h"
#include "sim/model/model.h"
#include "sim/model/ode.h"
#include "sim/model/ssa.h"
#include "sim/rng.h"

namespace swarmtune::cli {
namespace {

namespace model = sim::model;

// Flags shared by ode, ssa and fixed-points.
struct ModelFlags {
  int robots = 10;
  std::vector<double> radii;
  double theta = 0.01;
  double rho = 1667.0;
  double mu = 0.001;
  int capacity_of = 0;  // r0 first, as every output names the resources
  std::string entry = "perimeter";
  std::string capacity_rule = "relative";
  double packing_fraction = 0.5;
  double body_radius = 0.035;
  std::vector<double> appears_at;
  std::string capacity_from;  // capacity.csv of `swarmtune capacity`: S_i measured
  double duration = 3600.0;
  double sample_period = 1.0;
  std::string out;  // "" or "-" = stdout
};

void add_model_flags(CLI::App& cmd, ModelFlags& f, bool with_time) {
  cmd.add_option("--robots", f.robots, "group size N")->capture_default_str();
  cmd.add_option("--radii", f.radii, "resource radii in m, comma-separated (r0 first)")->delimiter(',')->required();
  // A rate here (s^-1), where the robots' --theta is a probability per 30 s decision: another name.
  cmd.add_option("--theta-rate", f.theta, "θ, leaving rate of a lone individual, s^-1 (Amé et al.: 0.01)")
      ->capture_default_str();
  cmd.add_option("--rho", f.rho, "ρ in Q = θ/(1 + ρ(X/S)²) (Amé et al.: 1667)")->capture_default_str();
  cmd.add_option("--mu", f.mu, "μ, entry rate of the capacity resource, s^-1 (Amé et al.: 0.001)")
      ->capture_default_str();
  cmd.add_option("--capacity-of", f.capacity_of, "resource (0 = r0, as in the outputs) whose capacity S equals N")
      ->capture_default_str();
  cmd.add_option("--entry", f.entry, "μ_i law: perimeter | area | constant")->capture_default_str();
  cmd.add_option("--capacity-rule", f.capacity_rule,
                 "S_i law: relative (S = N on --capacity-of, ∝ area) | packing (φ r²/b²)")
      ->capture_default_str();
  cmd.add_option("--capacity-from", f.capacity_from,
                 "S_i from the simulator: a table written by `swarmtune capacity --csv` (robots held at each "
                 "radius), interpolated at each --radii; replaces --capacity-rule");
  cmd.add_option("--packing-fraction", f.packing_fraction, "φ for --capacity-rule packing")->capture_default_str();
  cmd.add_option("--body-radius", f.body_radius, "b in m for --capacity-rule packing")->capture_default_str();
  cmd.add_option("--appears-at", f.appears_at, "per resource, s: when it appears (comma-separated)")->delimiter(',');
  if (with_time) {
    cmd.add_option("--duration", f.duration, "s")->capture_default_str();
    cmd.add_option("--sample-period", f.sample_period, "s between trace rows")->capture_default_str();
  }
  cmd.add_option("--out", f.out, "output file (default: stdout)");
}

model::Model build_model(const ModelFlags& f) {
  if (f.out != "-") sim::require_output_file(f.out, "--out");
  const int k = static_cast<int>(f.radii.size());
  if (k > 0 && (f.capacity_of < 0 || f.capacity_of >= k))
    throw std::invalid_argument(
        fmt::format("--capacity-of = {}: must be 0..{} (the resource, r0 first, whose capacity equals the group size)",
                    f.capacity_of, k - 1));
  model::ModelConfig c;
  c.robots = f.robots;
  c.radii = f.radii;
  c.capacity_index = f.capacity_of;
  c.theta = f.theta;
  c.rho = f.rho;
  c.mu = f.mu;
  c.entry = model::parse_entry_law(f.entry, "--entry");
  c.capacity = model::parse_capacity_rule(f.capacity_rule, "--capacity-rule");
  c.packing_fraction = f.packing_fraction;
  c.body_radius = f.body_radius;
  c.appears_at = f.appears_at;
  model::Model m = model::make_model(c);
  if (!f.capacity_from.empty()) {
    const auto curve =
        sim::parse_capacity_csv(sim::read_file(f.capacity_from, sim::kMaxSettingsBytes), f.capacity_from);
    for (std::size_t i = 0; i < f.radii.size(); ++i) {
      m.capacity[i] = sim::capacity_at(curve, f.radii[i], f.capacity_from);
      if (!(m.capacity[i] > 0.0))
        throw std::invalid_argument(fmt::format("--capacity-from {}: S = {} at radius {} m: must be > 0",
                                                f.capacity_from, m.capacity[i], f.radii[i]));
    }
    model::validate(m);
  }
  return m;
}

// The resolved settings, on stderr (stdout may be the CSV).
void print_settings(const std::string& command, const ModelFlags& f, bool with_time) {
  std::string radii;
  for (std::size_t i = 0; i < f.radii.size(); ++i) radii += fmt::format("{}r{} = {} m", i ? ", " : "", i, f.radii[i]);
  fmt::print(stderr,
             "model {}: N = {}, {}; θ = {} s^-1, ρ = {}, μ = {} s^-1, entry {}, capacity rule {} (S = N on r{}){}\n",
             command, f.robots, radii, f.theta, f.rho, f.mu, f.entry, f.capacity_rule, f.capacity_of,
             with_time ? fmt::format(", {} s sampled every {} s", f.duration, f.sample_period) : std::string());
}

void emit(const std::string& path, const std::string& content) {
  if (path.empty() || path == "-") {
    std::cout << content;
    std::cout.flush();
  } else {
    sim::write_file_atomic(path, content);
  }
}

std::string fixed_points_csv(const std::vector<model::FixedPoint>& points, int k) {
  std::string out = "point";
  for (int i = 0; i < k; ++i) out += fmt::format(",r{}", i);
  out += ",outside,stability,favoured,eigenvalues\n";
  for (std::size_t p = 0; p < points.size(); ++p) {
    const model::FixedPoint& fp = points[p];
    out += fmt::format("{}", p);
    for (double v : fp.x) out += fmt::format(",{:.6f}", v);
    out += fmt::format(",{:.6f},{},r{},", fp.outside, model::to_string(fp.stability), fp.favoured());
    // Eigenvalues in s^-1, ';'-separated, a+bi when complex.
    for (std::size_t e = 0; e < fp.eigenvalues.size(); ++e) {
      const auto& ev = fp.eigenvalues[e];
      out += e ? ";" : "";
      out += ev.imag() == 0.0 ? fmt::format("{:.6g}", ev.real()) : fmt::format("{:.6g}{:+.6g}i", ev.real(), ev.imag());
    }
    out += '\n';
  }
  return out;
}

void add_ode(CLI::App& parent) {
  auto flags = std::make_shared<ModelFlags>();
  auto ode = std::make_shared<model::OdeOptions>();
  CLI::App* cmd = parent.add_subcommand("ode", "expected occupancy trace of equation 2 (adaptive Dormand–Prince RK45)");
  add_model_flags(*cmd, *flags, true);
  cmd->add_option("--rtol", ode->rtol, "relative tolerance")->capture_default_str();
  cmd->add_option("--atol", ode->atol, "absolute tolerance, individuals")->capture_default_str();
  cmd->callback([flags, ode] {
    const model::Model m = build_model(*flags);
    print_settings("ode", *flags, true);
    const sim::OccupancyTrace trace =
        model::integrate_trace(m, flags->duration, flags->sample_period, flags->capacity_of, *ode);
    emit(flags->out, sim::trace_to_csv(trace));
  });
}

void add_ssa(CLI::App& parent) {
  auto flags = std::make_shared<ModelFlags>();
  auto seed = std::make_shared<std::uint64_t>(1);
  CLI::App* cmd = parent.add_subcommand("ssa", "one exact stochastic (Gillespie) run of equation 2 with N individuals");
  add_model_flags(*cmd, *flags, true);
  cmd->add_option("--seed", *seed, "master seed (stream derive_seed(seed, {model}))")
      ->capture_default_str()
      ->check(seed_validator());
  cmd->callback([flags, seed] {
    const model::Model m = build_model(*flags);
    print_settings(fmt::format("ssa (seed {})", *seed), *flags, true);
    sim::Rng rng(sim::derive_seed(*seed, {sim::stream_id(sim::Stream::model)}));
    const sim::OccupancyTrace trace =
        model::simulate_ssa(m, flags->duration, flags->sample_period, flags->capacity_of, rng);
    emit(flags->out, sim::trace_to_csv(trace));
  });
}

void add_fixed_points(CLI::App& parent) {
  auto flags = std::make_shared<ModelFlags>();
  CLI::App* cmd =
      parent.add_subcommand("fixed-points", "fixed points of equation 2 with Jacobian eigenvalues and stability");
  add_model_flags(*cmd, *flags, false);
  cmd->callback([flags] {
    const model::Model m = build_model(*flags);
    print_settings("fixed-points", *flags, false);
    emit(flags->out, fixed_points_csv(model::find_fixed_points(m), m.resources()));
  });
}

void add_fig1(CLI::App& parent) {
  struct Flags {
    model::Figure1Config config;
    std::vector<int> robots = {10};
    std::vector<double> durations = {36000.0};
    std::string entry = "perimeter";
    int bifurcation_points = 201;
    std::string out = "out/fig1";  // results/ holds the committed figures: only an explicit --out writes there
  };
  auto f = std::make_shared<Flags>();
  CLI::App* cmd = parent.add_subcommand(
      "fig1", "Figure 1: share of SSA trials choosing resource 1 vs resource 2's radius, and the ODE's fixed points");
  model::Figure1Config& cfg = f->config;
  cmd->add_option("--trials", cfg.trials, "trials per radius")->capture_default_str();
  cmd->add_option("--points", cfg.points, "log-spaced radii of resource 2")->capture_default_str();
  cmd->add_option("--ratio-min", cfg.ratio_min, "smallest r2/r1")->capture_default_str();
  cmd->add_option("--ratio-max", cfg.ratio_max, "largest r2/r1")->capture_default_str();
  cmd->add_option("--radius1", cfg.radius1, "m, resource 1 (a label: only r2/r1 matters)")->capture_default_str();
  cmd->add_option("--robots", f->robots, "group sizes N, comma-separated: one curve each")->delimiter(',');
  cmd->add_option("--durations", f->durations, "s, comma-separated: one curve each")->delimiter(',');
  cmd->add_option("--theta-rate", cfg.theta, "θ, leaving rate of a lone individual, s^-1")->capture_default_str();
  cmd->add_option("--rho", cfg.rho, "")->capture_default_str();
  cmd->add_option("--mu", cfg.mu, "s^-1")->capture_default_str();
  cmd->add_option("--entry", f->entry, "μ_i law: perimeter | area | constant")->capture_default_str();
  cmd->add_option("--seed", cfg.seed, "master seed")->capture_default_str()->check(seed_validator());
  cmd->add_option("--threads", cfg.threads, "0 = all hardware threads (results do not depend on it)")
      ->capture_default_str();
  cmd->add_option("--bifurcation-points", f->bifurcation_points, "log-spaced ratios for the fixed points")
      ->capture_default_str();
  cmd->add_option("--out", f->out, "directory for fig1.csv, bifurcation.csv, config.json")->capture_default_str();
  cmd->callback([f] {
    if (f->robots.empty()) throw std::invalid_argument("--robots = []: give at least one group size");
    if (f->durations.empty()) throw std::invalid_argument("--durations = []: give at least one duration (s)");
    // One curve per (N, duration): a value given twice would write its curve twice.
    for (std::size_t k = 0; k < f->robots.size(); ++k)
      for (std::size_t m = 0; m < k; ++m)
        if (f->robots[m] == f->robots[k])
          throw std::invalid_argument(fmt::format("--robots: {} is given twice (items {} and {}); each group size once",
                                                  f->robots[k], m + 1, k + 1));
    for (std::size_t k = 0; k < f->durations.size(); ++k)
      for (std::size_t m = 0; m < k; ++m)
        if (f->durations[m] == f->durations[k])
          throw std::invalid_argument(fmt::format(
              "--durations: {} is given twice (items {} and {}); each duration once", f->durations[k], m + 1, k + 1));
    if (f->bifurcation_points < 2)
      throw std::invalid_argument(fmt::format("--bifurcation-points = {}: must be >= 2", f->bifurcation_points));
    model::Figure1Config base = f->config;
    base.entry = model::parse_entry_law(f->entry, "--entry");
    // Validate every curve's config before any work.
    for (int n : f->robots)
      for (double d : f->durations) {
        model::Figure1Config c = base;
        c.robots = n;
        c.duration = d;
        model::validate(c);
      }
    sim::require_writable_dir(f->out, "--out");
    std::string sweep_csv, bif_csv;
    nlohmann::json curves = nlohmann::json::array();
    for (int n : f->robots) {
      for (double d : f->durations) {
        model::Figure1Config c = base;
        c.robots = n;
        c.duration = d;
        const auto start = std::chrono::steady_clock::now();
        const auto points = model::figure1_sweep(c);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::string csv = model::figure1_csv(c, points);
        sweep_csv += sweep_csv.empty() ? csv : csv.substr(csv.find('\n') + 1);
        // Timing goes to stderr: the files must not depend on the machine.
        fmt::print(stderr, "fig1: N = {}, T = {} s: {} radii x {} trials in {:.2f} s\n", n, d, c.points, c.trials,
                   seconds);
        curves.push_back({{"robots", n}, {"duration_s", d}});
      }
      model::Figure1Config c = base;
      c.robots = n;
      std::string csv = model::bifurcation_csv(c, model::figure1_bifurcation(c, f->bifurcation_points));
      bif_csv += bif_csv.empty() ? csv : csv.substr(csv.find('\n') + 1);
    }
    const nlohmann::json config = {
        {"command", "swarmtune model fig1"},
        {"trials", base.trials},
        {"points", base.points},
        {"ratio_min", base.ratio_min},
        {"ratio_max", base.ratio_max},
        {"radius1_m", base.radius1},
        {"theta_per_s", base.theta},
        {"rho", base.rho},
        {"mu_per_s", base.mu},
        {"entry", model::to_string(base.entry)},
        {"capacity", "relative: S1 = N, S2 = N (r2/r1)^2"},
        {"choice_rule", "resource with most individuals at the end; equal counts = tie (neither)"},
        {"ci", "95% Wilson score"},
        {"seed", base.seed},
        {"curves", curves},
        {"bifurcation_points", f->bifurcation_points},
    };
    sim::write_file_atomic(f->out + "/fig1.csv", sweep_csv);
    sim::write_file_atomic(f->out + "/bifurcation.csv", bif_csv);
    sim::write_file_atomic(f->out + "/config.json", config.dump(2) + "\n");
  });
}

}  // namespace

void add_model(CLI::App& app) {
  CLI::App* cmd =
      app.add_subcommand("model", "the mean-field model of equation 2: ODE, Gillespie SSA, fixed points, Figure 1");
  cmd->require_subcommand(1);
  add_ode(*cmd);
  add_ssa(*cmd);
  add_fixed_points(*cmd);
  add_fig1(*cmd);
}

}  // namespace swarmtune::cli
