#include "experiments/paper/calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "experiments/analysis/run.h"
#include "experiments/paper/runs.h"
#include "sim/capacity.h"
#include "sim/world.h"

namespace swarmtune::paper {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The targets' tolerances and units (docs/calibration.md, "The targets").
constexpr double kCapacityTargetAtLeast = 9.5, kCapacitySmallAtMost = 9.0, kCapacity20AtLeast = 19.0;
constexpr double kCapacityUnit10 = 0.5, kCapacityUnit20 = 1.0;
constexpr double kFig4bAtLeast = 33.0 / 35.0;
constexpr double kShareUnit = 0.1;
constexpr double kDiscriminatedAtLeast = 0.61;  // two-sided binomial p < 0.05 at 100 trials
constexpr double kRandomWithin = 0.1;           // |share − 0.5|
constexpr double kAdaptationSeconds = 720.0;
constexpr double kAdaptationFactor = 1.5;

// Seed tags of the targets: stable values, so a target's trials never depend on the others.
enum Tag : std::uint64_t { capacity_target = 1, capacity_small = 2, capacity_20 = 3, fig4b = 4, fig5b = 5, inset = 6 };

int target_of(const sim::Scenario& s) { return s.target_index(); }
int other_of(const sim::Scenario& s) {
  for (std::size_t i = 0; i < s.resources.size(); ++i)
    if (!s.resources[i].target) return static_cast<int>(i);
  return -1;
}
double target_radius(const sim::Scenario& s) { return s.resources[static_cast<std::size_t>(target_of(s))].radius; }

std::string ratio_name(double ratio) { return fmt::format("inset_{:g}", ratio); }

// The candidate's controller and readings on a copy of `base`.
sim::Scenario with_candidate(sim::Scenario base, const fitness::Candidate& candidate) {
  base.controller.theta = candidate.theta;
  base.controller.rho = candidate.rho;
  for (const fitness::Setting& setting : candidate.extra) sim::apply_setting(base, setting.key, setting.value);
  sim::validate(base);
  return base;
}

sim::Scenario with_ratio(sim::Scenario s, double ratio) {
  s.resources[static_cast<std::size_t>(other_of(s))].radius = target_radius(s) * std::sqrt(ratio);
  return s;
}

double median_of(std::vector<double> values, double infinite_as) {
  if (values.empty()) return infinite_as;
  for (double& v : values)
    if (!std::isfinite(v)) v = infinite_as;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// What one run reports: robots on the lone resource and its counts (capacity), whether the
// target was chosen (figures), or the adaptation time (Figure 5B, +∞ = never).
struct JobResult {
  sim::FillRun fill;
  bool chose_target = false;
  double adaptation = kInf;
  std::string error;
};

struct Job {
  std::size_t candidate = 0;
  std::size_t scenario = 0;  // index into that candidate's scenarios
  int kind = 0;              // 0 fill run, 1 choice at the end, 2 adaptation
  std::uint64_t seed = 0;
};

template <class F>
void run_jobs(int threads, std::size_t n, F&& job) {
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) job(i);
    });
  });
}

JobResult run_job(const sim::Scenario& scenario, int kind, std::uint64_t seed) {
  JobResult out;
  try {
    if (kind == 0) {
      out.fill = sim::fill_run(scenario, seed);
    } else if (kind == 1) {
      const sim::OccupancyTrace tr = sim::simulate(scenario, seed);
      out.chose_target = chosen_at_end({tr.counts.data() + tr.counts.size() - tr.columns(), tr.columns()},
                                       tr.resources) == target_of(scenario);
    } else {
      const int target = target_of(scenario), other = other_of(scenario);
      const double appears = std::max(scenario.resources[static_cast<std::size_t>(target)].appears_at,
                                      scenario.resources[static_cast<std::size_t>(other)].appears_at);
      std::optional<double> adapted;
      analysis::simulate_until(scenario, seed, [&](std::span<const double> row, double t) {
        if (t >= appears && row[static_cast<std::size_t>(1 + target)] > row[static_cast<std::size_t>(1 + other)]) {
          adapted = t - appears;
          return true;
        }
        return false;
      });
      out.adaptation = adapted ? *adapted : kInf;
    }
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  return out;
}

void check_count(const std::string& field, int count) {
  if (count < 1 || count > 100000)
    throw std::invalid_argument(fmt::format("{} = {}: must be a whole number in [1, 100000]", field, count));
}

void check_pair(const std::string& field, const sim::Scenario& s) {
  if (target_of(s) < 0 || other_of(s) < 0)
    throw std::invalid_argument(fmt::format("{} ({}): needs a target and one other resource", field, s.name));
}

}  // namespace

void validate(const CalibrationSetup& setup, const CalibrationCounts& counts) {
  check_count("capacity_runs", counts.capacity_runs);
  check_count("fig4b_trials", counts.fig4b_trials);
  check_count("inset_trials", counts.inset_trials);
  check_count("fig5b_trials", counts.fig5b_trials);
  for (const auto* s : {&setup.capacity10, &setup.capacity20})
    if (target_of(*s) < 0) throw std::invalid_argument(fmt::format("capacity scenario {}: needs a target", s->name));
  check_pair("fig4a scenario", setup.fig4a);
  check_pair("inset scenario", setup.inset);
  check_pair("fig5 scenario", setup.fig5);
  for (const auto* list : {&setup.discriminated_ratios, &setup.random_ratios})
    for (double r : *list)
      if (!(std::isfinite(r) && r > 0.0))
        throw std::invalid_argument(fmt::format("inset ratio = {}: must be a finite number > 0", r));
}

CalibrationPoint score_measures(const CalibrationSetup& setup, const CalibrationMeasures& m) {
  CalibrationPoint p;
  const auto add = [&p](std::string name, double measure, double error, std::string met_when) {
    p.terms.push_back({std::move(name), measure, std::max(0.0, error), std::move(met_when)});
  };
  add("capacity_target", m.capacity_target, (kCapacityTargetAtLeast - m.capacity_target) / kCapacityUnit10,
      fmt::format(">= {} robots of 10", kCapacityTargetAtLeast));
  add("capacity_small", m.capacity_small, (m.capacity_small - kCapacitySmallAtMost) / kCapacityUnit10,
      fmt::format("<= {} robots of 10", kCapacitySmallAtMost));
  add("capacity_20", m.capacity_20, (kCapacity20AtLeast - m.capacity_20) / kCapacityUnit20,
      fmt::format(">= {} robots of 20", kCapacity20AtLeast));
  add("fig4b", m.fig4b_share, (kFig4bAtLeast - m.fig4b_share) / kShareUnit, "share >= 33/35");
  for (std::size_t k = 0; k < setup.discriminated_ratios.size(); ++k) {
    const double share = k < m.discriminated_shares.size() ? m.discriminated_shares[k] : 0.0;
    add(ratio_name(setup.discriminated_ratios[k]), share, (kDiscriminatedAtLeast - share) / kShareUnit,
        fmt::format("share >= {}", kDiscriminatedAtLeast));
  }
  for (std::size_t k = 0; k < setup.random_ratios.size(); ++k) {
    const double share = k < m.random_shares.size() ? m.random_shares[k] : 0.0;
    add(ratio_name(setup.random_ratios[k]), share, (std::fabs(share - 0.5) - kRandomWithin) / kShareUnit,
        fmt::format("share within 0.5 ± {}", kRandomWithin));
  }
  const double median = std::isfinite(m.fig5b_median) ? m.fig5b_median : m.fig5b_never;
  const double log_off = std::fabs(std::log(std::max(median, 1.0) / kAdaptationSeconds));
  add("fig5b", median, (log_off - std::log(kAdaptationFactor)) / std::log(kAdaptationFactor),
      fmt::format("median within {} s ×/÷ {}", kAdaptationSeconds, kAdaptationFactor));
  for (const TargetTerm& t : p.terms) p.loss += t.error * t.error;
  return p;
}

std::vector<CalibrationPoint> score_candidates(const CalibrationSetup& setup, const CalibrationCounts& counts,
                                               std::span<const fitness::Candidate> candidates, std::uint64_t seed,
                                               sim::Stream purpose, std::uint64_t round, int threads) {
  validate(setup, counts);
  const std::size_t n = candidates.size();
  std::vector<CalibrationPoint> points(n);
  std::vector<std::vector<sim::Scenario>> scenarios(n);
  const auto key = [&](std::uint64_t tag, std::uint64_t a, std::uint64_t b) {
    return sim::derive_seed(seed, {sim::stream_id(purpose), round, tag, a, b});
  };

  // Phase 1: capacity, which also measures c_ref on the crowded target.
  std::vector<Job> jobs;
  for (std::size_t c = 0; c < n; ++c) {
    try {
      const sim::Scenario ten = with_candidate(setup.capacity10, candidates[c]);
      const sim::Scenario twenty = with_candidate(setup.capacity20, candidates[c]);
      scenarios[c] = {sim::lone_resource(ten, target_radius(ten)), sim::lone_resource(ten, setup.small_radius),
                      sim::lone_resource(twenty, target_radius(twenty))};
    } catch (const std::exception& e) {
      points[c].valid = false;
      points[c].error = fmt::format("the candidate's settings make an invalid scenario: {}", e.what());
      continue;
    }
    const std::uint64_t tags[3] = {capacity_target, capacity_small, capacity_20};
    for (std::size_t s = 0; s < 3; ++s)
      for (int t = 0; t < counts.capacity_runs; ++t)
        jobs.push_back({c, s, 0, key(tags[s], static_cast<std::uint64_t>(t), 0)});
  }
  std::vector<JobResult> results(jobs.size());
  run_jobs(threads, jobs.size(), [&](std::size_t j) {
    results[j] = run_job(scenarios[jobs[j].candidate][jobs[j].scenario], jobs[j].kind, jobs[j].seed);
  });
  std::vector<CalibrationMeasures> measures(n);
  std::vector<double> on(n * 3, 0.0), events(n, 0.0), windows(n, 0.0);
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    CalibrationPoint& p = points[job.candidate];
    if (!results[j].error.empty() && p.valid) p.valid = false, p.error = results[j].error;
    on[job.candidate * 3 + job.scenario] += results[j].fill.on;
    if (job.scenario == 0) {
      events[job.candidate] += results[j].fill.events;
      windows[job.candidate] += static_cast<double>(results[j].fill.windows);
    }
    p.simulations += 1;
  }
  for (std::size_t c = 0; c < n; ++c) {
    const double runs = counts.capacity_runs;
    measures[c].capacity_target = on[c * 3] / runs;
    measures[c].capacity_small = on[c * 3 + 1] / runs;
    measures[c].capacity_20 = on[c * 3 + 2] / runs;
    // D = 1 on the crowded target; fewer than half a collision per window cannot normalise it.
    points[c].c_ref = std::max(0.5, windows[c] > 0 ? events[c] / windows[c] : 0.0);
  }

  // Phase 2: the figures, with the measured c_ref.
  jobs.clear();
  const std::size_t ratios = setup.discriminated_ratios.size() + setup.random_ratios.size();
  for (std::size_t c = 0; c < n; ++c) {
    if (!points[c].valid) continue;
    const auto calibrated = [&](const sim::Scenario& base) {
      sim::Scenario s = with_candidate(base, candidates[c]);
      s.controller.density = sim::DensityMode::fixed_reference;
      s.controller.c_ref = points[c].c_ref;
      sim::validate(s);
      return s;
    };
    try {
      scenarios[c] = {calibrated(setup.fig4a), calibrated(setup.fig5)};
      for (double r : setup.discriminated_ratios) scenarios[c].push_back(calibrated(with_ratio(setup.inset, r)));
      for (double r : setup.random_ratios) scenarios[c].push_back(calibrated(with_ratio(setup.inset, r)));
    } catch (const std::exception& e) {
      points[c].valid = false;
      points[c].error = fmt::format("the candidate's settings make an invalid scenario: {}", e.what());
      continue;
    }
    for (int t = 0; t < counts.fig4b_trials; ++t)
      jobs.push_back({c, 0, 1, key(fig4b, static_cast<std::uint64_t>(t), 0)});
    for (int t = 0; t < counts.fig5b_trials; ++t)
      jobs.push_back({c, 1, 2, key(fig5b, static_cast<std::uint64_t>(t), 0)});
    std::size_t s = 2;
    for (const auto* list : {&setup.discriminated_ratios, &setup.random_ratios})
      for (double r : *list) {
        for (int t = 0; t < counts.inset_trials; ++t)
          jobs.push_back({c, s, 1, key(inset, ratio_key(r), static_cast<std::uint64_t>(t))});
        ++s;
      }
  }
  results.assign(jobs.size(), JobResult{});
  run_jobs(threads, jobs.size(), [&](std::size_t j) {
    results[j] = run_job(scenarios[jobs[j].candidate][jobs[j].scenario], jobs[j].kind, jobs[j].seed);
  });
  std::vector<double> chosen(n * (1 + ratios), 0.0);
  std::vector<std::vector<double>> adaptations(n);
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    CalibrationPoint& p = points[job.candidate];
    if (!results[j].error.empty() && p.valid) p.valid = false, p.error = results[j].error;
    p.simulations += 1;
    if (job.kind == 2) {
      adaptations[job.candidate].push_back(results[j].adaptation);
    } else {
      const std::size_t column = job.scenario == 0 ? 0 : job.scenario - 1;
      chosen[job.candidate * (1 + ratios) + column] += results[j].chose_target ? 1.0 : 0.0;
    }
  }
  const sim::Scenario& f5 = setup.fig5;
  const double appears = std::max(f5.resources[static_cast<std::size_t>(target_of(f5))].appears_at,
                                  f5.resources[static_cast<std::size_t>(other_of(f5))].appears_at);
  for (std::size_t c = 0; c < n; ++c) {
    if (!points[c].valid) continue;
    CalibrationMeasures& m = measures[c];
    const double* row = &chosen[c * (1 + ratios)];
    m.fig4b_share = row[0] / counts.fig4b_trials;
    for (std::size_t k = 0; k < ratios; ++k) {
      const double share = row[1 + k] / counts.inset_trials;
      (k < setup.discriminated_ratios.size() ? m.discriminated_shares : m.random_shares).push_back(share);
    }
    m.fig5b_never = f5.duration - appears;
    m.fig5b_median = median_of(adaptations[c], m.fig5b_never);
    const CalibrationPoint scored = score_measures(setup, m);
    points[c].terms = scored.terms;
    points[c].loss = scored.loss;
  }
  return points;
}

fitness::Evaluation to_evaluation(const fitness::Candidate& candidate, const CalibrationPoint& point) {
  fitness::Evaluation e;
  e.candidate = candidate;
  e.valid = point.valid;
  e.error = point.error;
  e.simulations = point.simulations;
  e.overall.fitness = point.valid ? -point.loss : 0.0;
  e.overall.ci_low = e.overall.ci_high = e.overall.fitness;
  e.overall.trials = static_cast<int>(point.simulations);
  return e;
}

nlohmann::json point_json(const fitness::Candidate& candidate, const CalibrationPoint& point) {
  nlohmann::json j;
  j["theta"] = candidate.theta;
  j["rho"] = candidate.rho;
  for (const fitness::Setting& setting : candidate.extra) j[setting.key] = setting.value;
  j["valid"] = point.valid;
  if (!point.valid) {
    j["error"] = point.error;
    return j;
  }
  j["c_ref"] = point.c_ref;
  j["loss"] = point.loss;
  nlohmann::json terms = nlohmann::json::object();
  int met = 0;
  for (const TargetTerm& t : point.terms) {
    terms[t.name] = {{"measure", t.measure}, {"error", t.error}, {"met_when", t.met_when}};
    met += t.error == 0.0;
  }
  j["met"] = met;
  j["terms"] = terms;
  j["simulations"] = point.simulations;
  return j;
}

fitness::Protocol calibration_protocol(const CalibrationSetup& setup, const CalibrationCounts& counts) {
  validate(setup, counts);
  fitness::Protocol p;
  p.name = "calibration";
  const auto add = [&p](std::string name, sim::Scenario s, int trials) {
    s.name = name;
    p.variants.push_back({std::move(name), std::move(s), trials});
  };
  add("capacity_target", sim::lone_resource(setup.capacity10, target_radius(setup.capacity10)), counts.capacity_runs);
  add("capacity_small", sim::lone_resource(setup.capacity10, setup.small_radius), counts.capacity_runs);
  add("capacity_20", sim::lone_resource(setup.capacity20, target_radius(setup.capacity20)), counts.capacity_runs);
  add("fig4b", setup.fig4a, counts.fig4b_trials);
  for (const auto* list : {&setup.discriminated_ratios, &setup.random_ratios})
    for (double r : *list) add(ratio_name(r), with_ratio(setup.inset, r), counts.inset_trials);
  add("fig5b", setup.fig5, counts.fig5b_trials);
  fitness::validate(p);
  return p;
}

double rho_events_max(double rho, double c_ref, double e_max) { return rho * (e_max / c_ref) * (e_max / c_ref); }

double rho_other_unit(double rho, sim::LeaveUnit unit, double window_seconds) {
  // At D = 1 the leave probability of a decision is 1/(1 + ρ) per decision and
  // 1 − exp(−T/(1 + ρ)) per second (θ = 1); the other unit's ρ gives the same probability.
  if (unit == sim::LeaveUnit::per_second) {
    const double p = -std::expm1(-window_seconds / (1.0 + rho));
    return 1.0 / p - 1.0;
  }
  const double p = 1.0 / (1.0 + rho);
  return window_seconds / -std::log1p(-p) - 1.0;
}

}  // namespace swarmtune::paper
