#include "experiments/paper/point_trials.h"

#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "experiments/analysis/run.h"
#include "experiments/paper/runs.h"

namespace swarmtune::paper {

namespace {

using Json = nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

const char* outcome_name(Outcome o) {
  switch (o) {
    case Outcome::chosen: return "chosen";
    case Outcome::decision_time: return "decision_time";
    case Outcome::adaptation_time: return "adaptation_time";
  }
  return "?";
}

// One trial per job; nothing is shared between trials, so a trial is a job alone.
class PointTrialJobs final : public fitness::Jobs {
 public:
  explicit PointTrialJobs(PointTrials point) : point_(std::move(point)) {}
  std::size_t jobs() const override { return static_cast<std::size_t>(point_.trials); }
  void run_range(std::size_t first, std::span<fitness::JobResult> out, int threads,
                 const std::function<bool()>& stop) const override {
    fitness::run_units(
        out.size(), threads, stop,
        [&](std::size_t k) {
          try {
            out[k].value = run_trial(point_, first + k);
          } catch (const std::exception& e) {
            out[k].error = e.what();
          }
        },
        [&](std::size_t k) { out[k].error = "stopped before it ran"; });
  }

 private:
  PointTrials point_;
};

}  // namespace

double run_trial(const PointTrials& p, std::size_t i) {
  const auto ti = static_cast<std::size_t>(1 + p.target), oi = static_cast<std::size_t>(1 + p.other);
  const double half = 0.5 * p.scenario.robots, appears = p.appears;
  analysis::StopRule stop;
  if (p.outcome == Outcome::decision_time) stop = [=](std::span<const double> row, double) { return row[ti] > half; };
  else if (p.outcome == Outcome::adaptation_time)
    stop = [=](std::span<const double> row, double t) { return t >= appears && row[ti] > row[oi]; };
  const sim::OccupancyTrace tr = analysis::simulate_until(p.scenario, sim::derive_seed(p.seed, {i}), stop);
  const std::span<const double> last(tr.counts.data() + tr.counts.size() - tr.columns(), tr.columns());
  if (p.outcome == Outcome::chosen) return chosen_at_end(last, tr.resources);
  return stop(last, tr.times.back()) ? tr.times.back() - appears : kInf;
}

std::vector<double> run_point(const PointTrials& point, int threads, fitness::Distributor* distributor,
                              Progress& progress) {
  const auto n = static_cast<std::size_t>(point.trials);
  std::vector<double> out(n);
  if (distributor == nullptr) {
    fitness::run_units(
        n, threads, {},
        [&](std::size_t i) {
          out[i] = run_trial(point, i);
          progress.tick();
        },
        [](std::size_t) {});
    progress.finish();
    return out;
  }
  const PointTrialJobs jobs(point);
  const std::string engine = kPointTrialJobs, text = point_trials_text(point);
  const std::function<bool()> no_stop;
  const fitness::Distributor::Batch batch{engine, text, {}, point.seed, 0, sim::Stream::trial, threads, no_stop};
  const std::uint64_t remote_before = distributor->jobs_remote();
  const std::vector<fitness::JobResult> results = distributor->run(batch, jobs);
  const std::uint64_t remote = distributor->jobs_remote() - remote_before;
  for (std::size_t i = 0; i < n; ++i) {
    // A trial fails only as a simulation does in one process (an invalid scenario), which the
    // figures report by throwing.
    if (!results[i].error.empty()) throw std::runtime_error(results[i].error);
    out[i] = results[i].value;
  }
  progress.finish_elsewhere(remote);
  return out;
}

std::string point_trials_text(const PointTrials& p) {
  const Json j = {{"scenario", sim::scenario_to_toml(p.scenario)},
                  {"seed", p.seed},
                  {"trials", p.trials},
                  {"outcome", outcome_name(p.outcome)},
                  {"target", p.target},
                  {"other", p.other},
                  {"appears", p.appears}};
  return j.dump();
}

PointTrials parse_point_trials(std::string_view text, const std::string& source) {
  const Json j = Json::parse(text, nullptr, false);
  const auto bad = [&](const std::string& what) { return std::invalid_argument(fmt::format("{}: {}", source, what)); };
  if (j.is_discarded() || !j.is_object()) throw bad("not a JSON object");
  for (const char* key : {"scenario", "seed", "trials", "outcome", "target", "other", "appears"})
    if (!j.contains(key)) throw bad(fmt::format("no '{}'", key));
  if (!j["scenario"].is_string() || !j["outcome"].is_string() || !j["seed"].is_number_unsigned() ||
      !j["trials"].is_number_integer() || !j["target"].is_number_integer() || !j["other"].is_number_integer() ||
      !j["appears"].is_number())
    throw bad("a field of the wrong type");
  PointTrials p;
  p.scenario = sim::parse_scenario(j["scenario"].get<std::string>(), source + ": scenario");
  p.seed = j["seed"].get<std::uint64_t>();
  p.trials = j["trials"].get<int>();
  p.target = j["target"].get<int>();
  p.other = j["other"].get<int>();
  p.appears = j["appears"].get<double>();
  const std::string outcome = j["outcome"].get<std::string>();
  bool known = false;
  for (Outcome o : {Outcome::chosen, Outcome::decision_time, Outcome::adaptation_time})
    if (outcome == outcome_name(o)) p.outcome = o, known = true;
  if (!known) throw bad(fmt::format("outcome = '{}': must be chosen, decision_time or adaptation_time", outcome));
  const int resources = static_cast<int>(p.scenario.resources.size());
  if (p.trials < 0) throw bad(fmt::format("trials = {}: must be >= 0", p.trials));
  for (const auto& [name, index] : {std::pair{"target", p.target}, std::pair{"other", p.other}})
    if (index < 0 || index >= resources)
      throw bad(fmt::format("{} = {}: must be a resource index in [0, {})", name, index, resources));
  if (!std::isfinite(p.appears)) throw bad("appears: must be finite");
  return p;
}

std::unique_ptr<fitness::Jobs> point_trial_jobs(const std::string& text) {
  return std::make_unique<PointTrialJobs>(parse_point_trials(text, "the point rank 0 sent"));
}

}  // namespace swarmtune::paper
