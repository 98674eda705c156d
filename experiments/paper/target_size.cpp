// swarmtune experiment target-size: the paper's procedure for the target's size, run in this
// simulator (fitness/target_size.h) for each group size of Table 1, beside the paper's radius.
// Candidate radii are factors of the paper's target radius for that group, so one settings file
// serves every group size.

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/paper/runs.h"
#include "fitness/target_size.h"

namespace swarmtune::paper {

void run_target_size(Context& c) {
  const Settings& s = c.settings;
  const std::vector<int> groups = s.integers("groups");
  const std::vector<double> factors = s.numbers("radius_factors");
  const int trials = s.integer("trials");
  if (trials < 1) throw std::invalid_argument(fmt::format("{}: trials = {}: must be >= 1", s.file().string(), trials));
  std::string csv = "set,theta,rho,robots,radius,factor,paper_target_radius,trials,worst_share,mean_share,preferred\n";
  std::string pairs_csv = "set,robots,radius_a,radius_b,trials,decided,wins_a,wins_b\n";
  nlohmann::json results = nlohmann::json::object();
  for (const ParamSet& set : c.sets) {
    nlohmann::json per = nlohmann::json::array();
    for (int n : groups) {
      const Table1Row& paper = table1_row(n);
      sim::Scenario scenario = table1_scenario(c, n, set);
      if (s.has("duration")) scenario.duration = s.number("duration");  // --quick shortens the runs
      fitness::TargetSizeOptions o;
      for (double f : factors) o.radii.push_back(std::round(paper.target_radius * f * 1e4) / 1e4);
      o.trials = trials;
      o.seed = trial_seed(c, {static_cast<std::uint64_t>(n)});
      o.threads = c.threads;
      const std::size_t k = o.radii.size();
      Progress progress(c.name, fmt::format("[{}] N = {}", set.label, n),
                        k * (k - 1) / 2 * static_cast<std::size_t>(trials));
      const fitness::TargetSizeResult r = fitness::find_target_size(scenario, o, [&] { progress.tick(); });
      progress.finish();
      const auto p = static_cast<std::size_t>(r.preferred);
      for (std::size_t i = 0; i < k; ++i) {
        csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", set.label, set.theta, set.rho, n, r.radii[i],
                           cell(std::round(r.radii[i] / paper.target_radius * 1e4) / 1e4), paper.target_radius, trials,
                           cell(r.worst_share[i]), cell(r.mean_share[i]), i == p ? 1 : 0);
        for (std::size_t j = i + 1; j < k; ++j)
          pairs_csv += fmt::format("{},{},{},{},{},{},{},{}\n", set.label, n, r.radii[i], r.radii[j], trials,
                                   r.decided[i][j], r.wins[i][j], r.wins[j][i]);
      }
      per.push_back({{"robots", n},
                     {"paper_target_radius", paper.target_radius},
                     {"derived_target_radius", r.radii[p]},
                     {"derived_over_paper", std::round(r.radii[p] / paper.target_radius * 1e4) / 1e4},
                     {"worst_share", r.worst_share[p]},
                     {"constantly_preferred", r.constant},
                     {"simulations", r.simulations}});
      fmt::print(
          "target-size [{}] N = {}: preferred radius {} m ({}× the paper's {} m), wins ≥ {:.0f}% of trials "
          "against every other radius{}\n",
          set.label, n, r.radii[p], cell(std::round(r.radii[p] / paper.target_radius * 1e4) / 1e4), paper.target_radius,
          100.0 * r.worst_share[p], r.constant ? " (constantly preferred)" : " (NOT constantly preferred)");
    }
    results[set.label] = per;
  }
  nlohmann::json summary = common_summary(c);
  summary["procedure"] =
      "every pair of candidate radii offered to the group (random placement); the trial's choice is its "
      "longest quorum episode; the derived target is the radius with the best worst-pairing win share";
  summary["results"] = results;
  write_text(c.out / "target_size.csv", csv);
  write_text(c.out / "target_size_pairs.csv", pairs_csv);
  write_json(c.out / "summary.json", summary);
}

}  // namespace swarmtune::paper
