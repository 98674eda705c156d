// The experiments behind `swarmtune experiment NAME`: what each one runs, measures and writes.
// Every output lands in context.out: NAME*.csv, summary.json (settings, parameter sets, the
// numbers the paper states next to ours). Point tables are resumable (experiments/paper/runs.h).

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/analysis/run.h"
#include "experiments/analysis/stats.h"
#include "experiments/paper/point_trials.h"
#include "experiments/paper/runs.h"
#include "fitness/choice.h"
#include "sim/model/figure1.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace swarmtune::paper {

namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int positive(const Settings& s, const std::string& key) {
  const int v = s.integer(key);
  if (v < 1) throw std::invalid_argument(fmt::format("{}: {} = {}: must be >= 1", s.file().string(), key, v));
  return v;
}

double level_of(const Settings& s) {
  const double level = s.number("ci_level", 0.95);
  if (level <= 0.0 || level >= 1.0)
    throw std::invalid_argument(fmt::format("{}: ci_level = {}: must be in (0, 1)", s.file().string(), level));
  return level;
}

int other_index(const sim::Scenario& scenario) {
  for (std::size_t i = 0; i < scenario.resources.size(); ++i)
    if (!scenario.resources[i].target) return static_cast<int>(i);
  throw std::invalid_argument(fmt::format("scenario {}: needs a second, non-target resource", scenario.name));
}

int target_index(const sim::Scenario& scenario) {
  const int t = scenario.target_index();
  if (t < 0) throw std::invalid_argument(fmt::format("scenario {}: no resource has target = true", scenario.name));
  return t;
}

// A set run on named readings says which (fig1's model has none).
Json set_json(const ParamSet& set) {
  Json j = {{"label", set.label}, {"theta", set.theta}, {"rho", set.rho}};
  if (!set.readings.empty()) j["readings"] = set.readings;
  return j;
}

Json ci_json(const analysis::MedianCi& ci) {
  return {{"median", json_number(ci.median)},
          {"ci_low", json_number(ci.low)},
          {"ci_high", json_number(ci.high)},
          {"ci_coverage", json_number(ci.coverage)},
          {"n", ci.n}};
}

Json fit_json(const analysis::LinearFit& fit) {
  return {{"slope", json_number(fit.slope)}, {"intercept", json_number(fit.intercept)}, {"r2", json_number(fit.r2)},
          {"slope_t", json_number(fit.t)},   {"slope_p", json_number(fit.p)},           {"points", fit.n}};
}

}  // namespace

int chosen_at_end(std::span<const double> row, int resources) {
  int best = -1;
  double most = -1.0;
  bool tie = false;
  for (int r = 0; r < resources; ++r) {
    const double v = row[static_cast<std::size_t>(1 + r)];
    if (v > most) most = v, best = r, tie = false;
    else if (v == most) tie = true;
  }
  return tie || most <= 0.0 ? -1 : best;
}

Json common_summary(const Context& c) {
  Json sets = Json::array();
  for (const ParamSet& set : c.sets) sets.push_back(set_json(set));
  return {{"experiment", c.name},
          {"quick", c.quick},
          {"command", c.command},
          {"seed", c.seed},
          {"settings_file", c.settings.file().filename().string()},
          {"settings", c.settings.as_json()},
          {"parameter_sets", sets},
          {"ga_params", c.params_from.empty() ? Json("absent: only the baseline set (parameter_sets) was run")
                                              : Json(c.params_from)}};
}

std::string join_values(const std::vector<double>& values) {
  std::string out;
  for (double v : values) {
    if (!out.empty()) out += ';';
    out += cell(v);
  }
  return out;
}

std::vector<double> split_values(const std::string& text) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size() && !text.empty()) {
    const std::size_t end = text.find(';', start);
    out.push_back(parse_cell(text.substr(start, end == std::string::npos ? std::string::npos : end - start)));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

namespace {

// ---------------------------------------------------------------------------------------------
// Figures 4A/B and 5A/B: robots on each resource over time, median and CI over the trials.

void run_timecourse(Context& c, bool adaptation) {
  const Settings& s = c.settings;
  sim::Scenario base = sim::load_scenario(s.path("scenario").string());
  if (s.has("duration")) base.duration = s.number("duration");
  sim::validate(base);
  const int trials = positive(s, "trials");
  const double level = level_of(s);
  const double period = s.number("output_period", 10.0);
  const long stride = std::max(1L, std::lround(period / base.sample_period));
  const int target = target_index(base), other = other_index(base);
  const std::string other_name =
      base.resources[static_cast<std::size_t>(other)].radius > base.resources[static_cast<std::size_t>(target)].radius
          ? "large"
          : "small";
  const double appears = std::max(base.resources[static_cast<std::size_t>(target)].appears_at,
                                  base.resources[static_cast<std::size_t>(other)].appears_at);

  std::string csv = "set,theta,rho,t,series,median,ci_low,ci_high,mean\n";
  std::string trial_csv =
      "set,theta,rho,trial,seed,outside,target," + other_name + ",chosen,decision_time_s,adaptation_time_s\n";
  Json summary = common_summary(c);
  summary["scenario"] = base.name;
  summary["robots"] = base.robots;
  summary["duration_s"] = base.duration;
  summary["trials"] = trials;
  summary["ci"] = fmt::format("{:g}% CI of the median from binomial order statistics", 100 * level);
  summary["series"] = {"outside", "target", other_name};
  Json results = Json::object();
  for (const ParamSet& set : c.sets) {
    const sim::Scenario scenario = with_params(base, set);
    Progress progress(c.name, fmt::format("[{}] {} trials", set.label, trials), static_cast<std::size_t>(trials));
    const std::vector<sim::OccupancyTrace> traces = run_batch<sim::OccupancyTrace>(
        c.threads, static_cast<std::size_t>(trials),
        [&](std::size_t i) { return sim::simulate(scenario, trial_seed(c, {i})); }, progress);
    const std::size_t samples = traces.front().samples();
    const int series_column[3] = {0, 1 + target, 1 + other};
    const char* series_name[3] = {"outside", "target", other_name.c_str()};
    std::vector<double> values(static_cast<std::size_t>(trials));
    for (std::size_t row = 0; row < samples; row += static_cast<std::size_t>(stride)) {
      for (int k = 0; k < 3; ++k) {
        double mean = 0.0;
        for (std::size_t i = 0; i < traces.size(); ++i) {
          values[i] = traces[i].counts[row * traces[i].columns() + static_cast<std::size_t>(series_column[k])];
          mean += values[i];
        }
        const analysis::MedianCi ci = analysis::median_ci(values, level);
        csv += fmt::format("{},{},{},{},{},{},{},{},{}\n", set.label, set.theta, set.rho, traces.front().times[row],
                           series_name[k], cell(ci.median), cell(ci.low), cell(ci.high),
                           cell(mean / static_cast<double>(trials)));
      }
    }
    int chose_target = 0, chose_other = 0, ties = 0, adapted = 0;
    std::vector<double> decisions, adaptations, final_target, final_other;
    double adapted_sum = 0.0;
    for (std::size_t i = 0; i < traces.size(); ++i) {
      const sim::OccupancyTrace& tr = traces[i];
      const std::span<const double> last(tr.counts.data() + tr.counts.size() - tr.columns(), tr.columns());
      const int chosen = chosen_at_end(last, tr.resources);
      (chosen == target ? chose_target : chosen == other ? chose_other : ties) += 1;
      const std::optional<double> d = fitness::first_time_above(tr, target, 0.5);
      decisions.push_back(d ? *d : kInf);
      const std::optional<double> a = fitness::first_time_more(tr, target, other);
      adaptations.push_back(a ? *a - appears : kInf);
      if (a) ++adapted, adapted_sum += *a - appears;
      final_target.push_back(last[static_cast<std::size_t>(1 + target)]);
      final_other.push_back(last[static_cast<std::size_t>(1 + other)]);
      trial_csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", set.label, set.theta, set.rho, i,
                               trial_seed(c, {i}), last[0], final_target.back(), final_other.back(),
                               chosen == target  ? "target"
                               : chosen == other ? other_name
                                                 : "tie",
                               cell(decisions.back()), cell(adaptations.back()));
    }
    Json r = set_json(set);
    r["chose_target"] = chose_target;
    r["chose_" + other_name] = chose_other;
    r["ties"] = ties;
    r["share_target"] = static_cast<double>(chose_target) / trials;
    r["binomial_p_vs_half"] = analysis::binomial_test(chose_target, chose_target + chose_other);
    r["final_target"] = ci_json(analysis::median_ci(final_target, level));
    r["final_" + other_name] = ci_json(analysis::median_ci(final_other, level));
    r["decision_time_s"] = ci_json(analysis::median_ci(decisions, level));
    r["decision_time_s"]["never"] = std::count(decisions.begin(), decisions.end(), kInf);
    if (adaptation) {
      r["adaptation_time_s"] = ci_json(analysis::median_ci(adaptations, level));
      r["adaptation_time_s"]["adapted"] = adapted;
      r["adaptation_time_s"]["never"] = trials - adapted;
      r["adaptation_time_s"]["mean_of_adapted"] = json_number(adapted ? adapted_sum / adapted : kNaN);
      r["adaptation_time_s"]["measured_from"] = fmt::format("the target's appearance at {} s", appears);
    }
    results[set.label] = r;
  }
  summary["results"] = results;
  if (adaptation) summary["paper"] = {{"mean_adaptation_time_s_10_robots", 720.0}};
  else summary["paper"] = {{"outcome", "at the end of all trials the robots have selected the target"}};
  write_text(c.out / (c.name + ".csv"), csv);
  write_text(c.out / (c.name + "_trials.csv"), trial_csv);
  write_json(c.out / "summary.json", summary);
}

// ---------------------------------------------------------------------------------------------
// Figure 4C: share of trials choosing the target against the other resource's area ratio.

struct ChoiceSweep {
  double alpha = 0.05;
};

struct ChoicePoint {
  double ratio = 1.0;
  int target = 0, other = 0, ties = 0, trials = 0;
  double share = 0.0, p = 1.0;
  bool discriminates = false;  // p < alpha and the target won more often
};

ChoicePoint choice_point(Context& c, PointTable& table, const sim::Scenario& base, const ParamSet& set, double ratio,
                         int trials, double alpha, const std::string& what) {
  const int target = target_index(base), other = other_index(base);
  sim::Scenario scenario = with_params(base, set);
  scenario.resources[static_cast<std::size_t>(other)].radius =
      scenario.resources[static_cast<std::size_t>(target)].radius * std::sqrt(ratio);
  const std::vector<std::string> key = {set.label,
                                        cell(set.theta),
                                        cell(set.rho),
                                        std::to_string(base.robots),
                                        cell(ratio),
                                        std::to_string(trials),
                                        std::to_string(c.seed),
                                        cell(base.duration),
                                        cell(base.resources[static_cast<std::size_t>(target)].radius)};
  ChoicePoint p;
  p.ratio = ratio;
  p.trials = trials;
  if (const auto* row = table.find(key)) {
    p.target = std::stoi((*row)[table.column("target")]);
    p.other = std::stoi((*row)[table.column("other")]);
    p.ties = std::stoi((*row)[table.column("ties")]);
  } else {
    Progress progress(c.name, what, static_cast<std::size_t>(trials));
    const PointTrials point{scenario, trial_seed(c, {static_cast<std::uint64_t>(base.robots), ratio_key(ratio)}),
                            trials,   Outcome::chosen,
                            target,   other};
    for (double ch : point_numbers(c, point, progress)) (ch == target ? p.target : ch == other ? p.other : p.ties) += 1;
  }
  p.share = static_cast<double>(p.target) / trials;
  p.p = analysis::binomial_test(p.target, p.target + p.other);
  // A shard holds a share of the trials, so it scans every ratio (Context::shard_count).
  p.discriminates = p.p < alpha && p.target > p.other && c.shard_count == 1;
  std::vector<std::string> row = key;
  for (const std::string& v : {cell(scenario.resources[static_cast<std::size_t>(other)].radius),
                               std::to_string(p.target), std::to_string(p.other), std::to_string(p.ties), cell(p.share),
                               cell(p.p), std::string(p.discriminates ? "1" : "0")})
    row.push_back(v);
  table.add(row);
  return p;
}

// Thresholds from a full sweep: on each side of 1, the ratio nearest 1 from which every point
// further out discriminates (NaN if the outermost point does not).
std::pair<double, double> thresholds(const std::vector<ChoicePoint>& points) {
  double low = kNaN, high = kNaN;
  for (const ChoicePoint& p : points) {  // ascending ratios
    if (p.ratio >= 1.0) break;
    if (!p.discriminates) break;
    low = p.ratio;
  }
  for (auto it = points.rbegin(); it != points.rend(); ++it) {
    if (it->ratio <= 1.0) break;
    if (!it->discriminates) break;
    high = it->ratio;
  }
  return {low, high};
}

void run_fig4c_impl(Context& c) {
  const Settings& s = c.settings;
  ChoiceSweep sweep;
  sweep.alpha = s.number("alpha", 0.05);
  Json summary = common_summary(c);
  summary["choice_rule"] = "the resource with most robots at the end; equal counts = tie (counted as not the target)";
  summary["test"] = fmt::format(
      "exact two-sided binomial test of target vs other choices (ties left out) against 1/2, "
      "p < {}; a point discriminates when p < alpha and the target won more often",
      sweep.alpha);
  Json results = Json::object();

  // Inset: 10 robots, every ratio.
  sim::Scenario inset = sim::load_scenario(s.path("inset_scenario").string());
  if (s.has("inset_duration")) inset.duration = s.number("inset_duration");
  std::vector<double> ratios =
      analysis::log_spaced(s.number("inset_ratio_min"), s.number("inset_ratio_max"), positive(s, "inset_points"));
  if (s.has("inset_extra_ratios"))
    for (double r : s.numbers("inset_extra_ratios")) ratios.push_back(r);
  std::sort(ratios.begin(), ratios.end());
  ratios.erase(std::unique(ratios.begin(), ratios.end()), ratios.end());
  for (double r : ratios)
    if (!(r > 0.0)) throw std::invalid_argument(fmt::format("{}: ratio {}: must be > 0", s.file().string(), r));
  const int inset_trials = positive(s, "inset_trials");
  PointTable inset_table(c.out / "fig4c_inset.csv", choice_columns(), 9, provenance(c));

  // Main: Table 1's scaling, ratios above 1 scanned upwards.
  const std::vector<int> sizes = s.integers("main_sizes");
  std::vector<double> main_ratios = s.numbers("main_ratios");
  std::sort(main_ratios.begin(), main_ratios.end());
  const int main_trials = positive(s, "main_trials");
  PointTable main_table(c.out / "fig4c_main.csv", choice_columns(), 9, provenance(c));
  std::string main_csv = "set,theta,rho,robots,target_radius,arena_radius,duration,threshold_ratio,min_difference\n";

  for (const ParamSet& set : c.sets) {
    std::vector<ChoicePoint> points;
    for (double r : ratios)
      points.push_back(choice_point(c, inset_table, inset, set, r, inset_trials, sweep.alpha,
                                    fmt::format("inset [{}] N = {}, area ratio {:.3f}", set.label, inset.robots, r)));
    const auto [low, high] = thresholds(points);
    // Also the discriminating ratio nearest 1 on each side, whatever lies further out.
    double near_low = kNaN, near_high = kNaN;
    for (const ChoicePoint& p : points) {
      if (!p.discriminates) continue;
      if (p.ratio < 1.0) near_low = p.ratio;
      if (p.ratio > 1.0 && std::isnan(near_high)) near_high = p.ratio;
    }
    Json r = set_json(set);
    r["inset"] = {{"robots", inset.robots},
                  {"trials_per_ratio", inset_trials},
                  {"ratios", ratios.size()},
                  {"lower_threshold_ratio", json_number(low)},
                  {"upper_threshold_ratio", json_number(high)},
                  {"lower_min_difference", json_number(1.0 - low)},
                  {"upper_min_difference", json_number(high - 1.0)},
                  {"threshold_rule", "nearest 1 from which every ratio further out discriminates"},
                  {"nearest_discriminating_below", json_number(near_low)},
                  {"nearest_discriminating_above", json_number(near_high)}};

    std::vector<double> xs, ys;
    Json per_size = Json::array();
    for (int n : sizes) {
      const sim::Scenario base = table1_scenario(c, n, set);
      sim::Scenario scaled = base;
      if (s.has("main_duration")) scaled.duration = s.number("main_duration");
      // Scan upwards; stop at two discriminating ratios in a row (the first is the threshold), so
      // a single chance success below the true threshold does not end the scan.
      double threshold = kNaN;
      for (std::size_t k = 0; k < main_ratios.size(); ++k) {
        const ChoicePoint p =
            choice_point(c, main_table, scaled, set, main_ratios[k], main_trials, sweep.alpha,
                         fmt::format("main [{}] N = {}, area ratio {:.3f}", set.label, n, main_ratios[k]));
        if (!p.discriminates) {
          threshold = kNaN;
          continue;
        }
        if (std::isnan(threshold)) threshold = main_ratios[k];
        else break;  // the second in a row
        if (k + 1 == main_ratios.size()) break;
      }
      const double diff = threshold - 1.0;
      main_csv += fmt::format("{},{},{},{},{},{},{},{},{}\n", set.label, set.theta, set.rho, n,
                              base.resources[static_cast<std::size_t>(target_index(base))].radius, base.arena_radius,
                              scaled.duration, cell(threshold), cell(diff));
      per_size.push_back(
          {{"robots", n}, {"threshold_ratio", json_number(threshold)}, {"min_difference", json_number(diff)}});
      if (std::isfinite(diff)) xs.push_back(n), ys.push_back(diff);
    }
    r["main"] = {{"trials_per_point", main_trials},
                 {"sizes", per_size},
                 {"fit_min_difference_vs_robots", fit_json(analysis::linear_fit(xs, ys))}};
    results[set.label] = r;
  }
  summary["results"] = results;
  summary["paper"] = {{"inset_lower_ratio", 0.73},
                      {"inset_upper_ratio", 1.73},
                      {"min_difference_10", 0.73},
                      {"min_difference_100", 0.31},
                      {"fit_r2", 0.76},
                      {"trials_per_point", 100}};
  summary["reused_points"] = inset_table.reused() + main_table.reused();
  write_text(c.out / "fig4c_main_summary.csv", main_csv);
  write_json(c.out / "summary.json", summary);
}

// ---------------------------------------------------------------------------------------------
// Figures 4D and 5C: the median time to an event against group size, runs stopped at the event
// and censored at their cap.

struct TimedSweep {
  bool adaptation = false;  // false: decision (target holds most robots); true: target > large
};

void run_timed(Context& c, TimedSweep kind) {
  const Settings& s = c.settings;
  const std::vector<int> sizes = s.integers("sizes");
  const int trials = positive(s, "trials");
  const double level = level_of(s);
  const double cap_factor = s.number("cap_factor", 1.0);
  // The cap scales Table 1's durations (up to an hour): beyond 100× a run would be days of robot
  // time per trial, and far beyond it a duration no scenario takes (1e12 × 3600 s).
  if (!(cap_factor > 0.0 && cap_factor <= 100.0))
    throw std::invalid_argument(fmt::format(
        "{}: cap_factor = {}: must be a number in (0, 100] (the multiple of Table 1's duration a run may last)",
        s.file().string(), cap_factor));
  const double appear_s = kind.adaptation ? s.number("appears_at") : 0.0;
  const bool scale_appear = kind.adaptation && s.text("appears_at_scaling") == "duration";
  if (kind.adaptation && !scale_appear && s.text("appears_at_scaling") != "fixed")
    throw std::invalid_argument(
        fmt::format("{}: appears_at_scaling must be \"duration\" or \"fixed\"", s.file().string()));

  PointTable table(c.out / (c.name + ".csv"), time_columns(), 8, provenance(c));
  Json summary = common_summary(c);
  summary["event"] = kind.adaptation ? "first sample after the target appears at which it holds more robots than the "
                                       "large resource; time measured from its appearance"
                                     : "first sample at which the target holds more than half the robots";
  summary["censoring"] =
      "a run that never reaches the event by its cap counts as +inf: it is in the median's rank "
      "order above every observation, so the median (and CI bound) is defined while fewer than "
      "half (resp. the rank's share) of the runs are censored; otherwise reported as null";
  Json results = Json::object();
  for (const ParamSet& set : c.sets) {
    std::vector<double> xs, ys;
    Json per_size = Json::array();
    for (int n : sizes) {
      sim::Scenario scenario = table1_scenario(c, n, set);
      const double table_duration = scenario.duration;
      // Both rounded to the 0.1 s control step the scenario requires.
      scenario.duration = std::round(cap_factor * table_duration / scenario.control_step) * scenario.control_step;
      const int target = target_index(scenario), other = other_index(scenario);
      double appears = 0.0;
      if (kind.adaptation) {
        appears = scale_appear ? appear_s * table_duration / 3600.0 : appear_s;
        appears = std::round(appears / scenario.control_step) * scenario.control_step;
        scenario.resources[static_cast<std::size_t>(target)].appears_at = appears;
      }
      sim::validate(scenario);
      const std::vector<std::string> key = {set.label,
                                            cell(set.theta),
                                            cell(set.rho),
                                            std::to_string(n),
                                            std::to_string(trials),
                                            std::to_string(c.seed),
                                            cell(scenario.duration),
                                            cell(appears)};
      std::vector<double> times;
      if (const auto* row = table.find(key)) {
        times = split_values((*row)[table.column("times_s")]);
      } else {
        Progress progress(c.name, fmt::format("[{}] N = {}, cap {:g} s", set.label, n, scenario.duration),
                          static_cast<std::size_t>(trials));
        const PointTrials point{scenario, trial_seed(c, {static_cast<std::uint64_t>(n)}),
                                trials,   kind.adaptation ? Outcome::adaptation_time : Outcome::decision_time,
                                target,   other,
                                appears};
        times = point_numbers(c, point, progress);
      }
      const analysis::MedianCi ci = analysis::median_ci(times, level);
      int reached = 0;
      double sum = 0.0;
      for (double t : times)
        if (std::isfinite(t)) ++reached, sum += t;
      const double mean = reached ? sum / reached : kNaN;
      std::vector<std::string> row = key;
      for (const std::string& v : {std::to_string(reached), std::to_string(trials - reached), cell(ci.median),
                                   cell(ci.low), cell(ci.high), cell(mean), join_values(times)})
        row.push_back(v);
      table.add(row);
      Json item = ci_json(ci);
      item["robots"] = n;
      item["cap_s"] = scenario.duration;
      item["appears_at_s"] = appears;
      item["reached"] = reached;
      item["censored"] = trials - reached;
      item["mean_of_reached_s"] = json_number(mean);
      per_size.push_back(item);
      if (std::isfinite(ci.median)) {
        xs.push_back(n);
        ys.push_back(kind.adaptation ? std::log(ci.median) : ci.median);
      }
    }
    Json r = set_json(set);
    r["trials_per_size"] = trials;
    r["sizes"] = per_size;
    const analysis::LinearFit fit = analysis::linear_fit(xs, ys);
    if (kind.adaptation) {
      r["fit_log_median_vs_robots"] = fit_json(fit);
      r["fit_log_median_vs_robots"]["model"] = "median ≈ exp(intercept + slope·N)";
      r["fit_log_median_vs_robots"]["predicted_100_s"] = json_number(std::exp(fit.intercept + fit.slope * 100.0));
    } else {
      r["fit_median_vs_robots"] = fit_json(fit);
    }
    results[set.label] = r;
  }
  summary["results"] = results;
  summary["trials"] = trials;
  summary["cap"] = fmt::format("{:g} x Table 1's duration for each group size", cap_factor);
  if (kind.adaptation)
    summary["paper"] = {
        {"adaptation_time_100_s", 3.13e6}, {"fit_r2", 0.96}, {"mean_adaptation_10_s", 720.0}, {"trials_per_size", 100}};
  else summary["paper"] = {{"fit_r2", 0.97}, {"trend", "linear in group size"}};
  summary["reused_points"] = table.reused();
  write_json(c.out / "summary.json", summary);
}

}  // namespace

void run_fig4ab(Context& c) { run_timecourse(c, false); }
void run_fig5ab(Context& c) { run_timecourse(c, true); }
void run_fig4c(Context& c) { run_fig4c_impl(c); }
void run_fig4d(Context& c) { run_timed(c, {false}); }
void run_fig5c(Context& c) { run_timed(c, {true}); }

// ---------------------------------------------------------------------------------------------
// Table 1: the scaling, and one robot alone in each setup.

void run_table1(Context& c) {
  const Settings& s = c.settings;
  const std::vector<int> sizes = s.integers("sizes");
  const int trials = positive(s, "trials");
  const double level = level_of(s);
  std::string csv =
      "set,theta,rho,robots,setup,target_radius,arena_radius,duration,paper_target_radius,paper_arena_radius,"
      "paper_duration,target_over_arena,duration_over_arena,trials,search_share_mean,search_share_median,"
      "search_share_ci_low,search_share_ci_high,first_find_over_T_median,first_find_never,visits_mean\n";
  Json summary = common_summary(c);
  summary["measure"] =
      "one robot alone (θ, ρ as given: alone D = 0, so it leaves at every 30 s decision with "
      "probability θ) in each Table 1 setup; search share = fraction of samples off every resource";
  Json results = Json::object();
  for (const ParamSet& set : c.sets) {
    Json per = Json::array();
    for (const std::string setup : {"both", "target_only"}) {
      std::vector<double> shares_by_size;
      for (int n : sizes) {
        const Table1Row& paper = table1_row(n);
        sim::Scenario scenario = table1_scenario(c, n, set);
        const double target_radius = scenario.resources[static_cast<std::size_t>(target_index(scenario))].radius;
        scenario.robots = 1;
        if (setup == std::string("target_only")) {
          const int t = target_index(scenario);
          scenario.resources = {scenario.resources[static_cast<std::size_t>(t)]};
        }
        struct Out {
          double share = 0, first = 0;
          int visits = 0;
        };
        Progress progress(c.name, fmt::format("[{}] {} N = {}", set.label, setup, n), static_cast<std::size_t>(trials));
        const std::vector<Out> outs = run_batch<Out>(
            c.threads, static_cast<std::size_t>(trials),
            [&](std::size_t i) {
              const sim::OccupancyTrace tr = sim::simulate(scenario, trial_seed(c, {static_cast<std::uint64_t>(n), i}));
              Out o;
              o.first = kInf;
              bool was_on = false;
              for (std::size_t k = 0; k < tr.samples(); ++k) {
                const bool on = tr.outside(k) < 0.5;
                if (on && !std::isfinite(o.first)) o.first = tr.times[k] / tr.duration;
                if (on && !was_on) ++o.visits;
                was_on = on;
                o.share += on ? 0.0 : 1.0;
              }
              o.share /= static_cast<double>(tr.samples());
              return o;
            },
            progress);
        std::vector<double> shares, firsts;
        double mean = 0.0, visits = 0.0;
        int never = 0;
        for (const Out& o : outs) {
          shares.push_back(o.share), firsts.push_back(o.first);
          mean += o.share, visits += o.visits;
          never += std::isfinite(o.first) ? 0 : 1;
        }
        mean /= trials;
        visits /= trials;
        const analysis::MedianCi ci = analysis::median_ci(shares, level);
        const double first = analysis::median(firsts);
        csv +=
            fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", set.label, set.theta,
                        set.rho, n, setup, target_radius, scenario.arena_radius, scenario.duration, paper.target_radius,
                        paper.arena_radius, paper.duration, cell(target_radius / scenario.arena_radius),
                        cell(scenario.duration / scenario.arena_radius), trials, cell(mean), cell(ci.median),
                        cell(ci.low), cell(ci.high), cell(first), never, cell(visits));
        per.push_back({{"robots", n},
                       {"setup", setup},
                       {"search_share_mean", mean},
                       {"search_share_median", ci_json(ci)},
                       {"first_find_over_T_median", json_number(first)},
                       {"visits_mean", visits}});
        shares_by_size.push_back(mean);
      }
      const auto [lo, hi] = std::minmax_element(shares_by_size.begin(), shares_by_size.end());
      results[set.label + "_" + setup + "_search_share_range"] = {json_number(*lo), json_number(*hi)};
    }
    results[set.label] = per;
  }
  summary["results"] = results;
  summary["paper"] = {
      {"intent",
       "a single robot alone spends the same proportion of the duration looking for the resources at every size"}};
  write_text(c.out / "table1.csv", csv);
  write_json(c.out / "summary.json", summary);
}

// ---------------------------------------------------------------------------------------------
// Figure 1: the mean-field model's sweep (sim/model/figure1.h), settings from fig1.toml.

void run_fig1(Context& c) {
  const Settings& s = c.settings;
  sim::model::Figure1Config config;
  config.robots = s.integer("robots", config.robots);
  config.trials = s.integer("trials", config.trials);
  config.points = s.integer("points", config.points);
  config.ratio_min = s.number("ratio_min", config.ratio_min);
  config.ratio_max = s.number("ratio_max", config.ratio_max);
  config.duration = s.number("duration", config.duration);
  config.theta = s.number("theta", config.theta);
  config.rho = s.number("rho", config.rho);
  config.mu = s.number("mu", config.mu);
  config.seed = c.seed;
  config.threads = c.threads;
  sim::model::validate(config);
  const std::vector<sim::model::Figure1Point> points = sim::model::figure1_sweep(config);
  write_text(c.out / "fig1.csv", sim::model::figure1_csv(config, points));
  Json summary = common_summary(c);
  summary["note"] =
      "the model's own θ (s⁻¹), ρ, μ from fig1.toml (Amé et al. 2006); --theta/--rho/--params-from do "
      "not apply. `swarmtune model fig1` is the full command (bifurcation data too).";
  Json rows = Json::array();
  for (const auto& p : points)
    rows.push_back({{"ratio", p.ratio}, {"share1", p.share1}, {"ci", {p.ci_low, p.ci_high}}, {"trials", p.trials}});
  summary["points"] = rows;
  write_json(c.out / "summary.json", summary);
}

}  // namespace swarmtune::paper
