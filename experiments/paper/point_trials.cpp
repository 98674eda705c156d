#include "experiments/paper/point_trials.h"

#include <charconv>
#include <cmath>
#include <cstdio>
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
  if (distributor == nullptr)
    return run_batch<double>(
        threads, n, [&](std::size_t i) { return run_trial(point, i); }, progress);
  const PointTrialJobs jobs(point);
  const std::string engine = fitness::kPointJobs, text = point_trials_text(point);
  const std::function<bool()> no_stop;
  const fitness::Distributor::Batch batch{engine, text, {}, point.seed, 0, sim::Stream::trial, threads, no_stop};
  const std::uint64_t remote_before = distributor->jobs_remote();
  const std::vector<fitness::JobResult> results = distributor->run(batch, jobs);
  const std::uint64_t remote = distributor->jobs_remote() - remote_before;
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    // A trial fails only as a simulation does in one process (an invalid scenario), which the
    // figures report by throwing.
    if (!results[i].error.empty()) throw std::runtime_error(results[i].error);
    out[i] = results[i].value;
  }
  progress.finish_all(fmt::format(", {} on other ranks", remote));
  return out;
}

std::vector<double> point_numbers(const Context& c, const PointTrials& point, Progress& progress) {
  const auto n = static_cast<std::size_t>(point.trials);
  if (!c.trials) return run_point(point, c.threads, c.distributor, progress);
  const std::string text = point_trials_text(point);
  if (c.shard_count == 1) {
    std::size_t found = 0;
    std::vector<double> out = c.trials->find(text, n, &found);
    if (found != n)
      throw std::invalid_argument(fmt::format(
          "--merge-trials: the shard files hold {} of the {} trials of {}: {} (a shard missing or stopped, or "
          "shards made with other settings, flags or seed)",
          found, n, c.name, progress.what()));
    progress.finish_all(", from the shard files");
    return out;
  }
  // This shard's trials: i = I, I + N, ...
  const auto first = static_cast<std::size_t>(c.shard_index), stride = static_cast<std::size_t>(c.shard_count);
  const std::vector<double> mine = run_batch<double>(
      c.threads, shard_trials(n, first, stride), [&](std::size_t k) { return run_trial(point, first + k * stride); },
      progress);
  std::vector<double> out(n, std::numeric_limits<double>::quiet_NaN());
  c.trials->add_point(text, n);
  for (std::size_t k = 0; k < mine.size(); ++k) {
    out[first + k * stride] = mine[k];
    c.trials->add(text, first + k * stride, mine[k], "this shard");
  }
  return out;
}

std::size_t shard_trials(std::size_t trials, std::size_t index, std::size_t count) {
  return trials > index ? (trials - index + count - 1) / count : 0;
}

void TrialStore::add_point(const std::string& point, std::size_t trials) {
  const auto [at, fresh] = points_.emplace(point, Point{trials, {}});
  if (!fresh && at->second.trials != trials)
    throw std::invalid_argument(fmt::format("a point given {} and {} trials", at->second.trials, trials));
}

void TrialStore::add(const std::string& point, std::size_t trial, double value, const std::string& source) {
  const auto p = points_.find(point);
  if (p == points_.end()) throw std::logic_error("TrialStore::add: a trial of a point never added");
  const auto [at, fresh] = p->second.values.emplace(trial, value);
  // Bit for bit: the same trial of the same point always gives the same number.
  if (!fresh && at->second != value)
    throw std::invalid_argument(fmt::format("{}: trial {} of a point is {} there but {} in another shard file", source,
                                            trial, cell(value), cell(at->second)));
}

std::vector<double> TrialStore::find(const std::string& point, std::size_t trials, std::size_t* found) const {
  *found = 0;
  const auto it = points_.find(point);
  if (it == points_.end()) return {};
  std::vector<double> out;
  for (std::size_t i = 0; i < trials; ++i) {
    const auto v = it->second.values.find(i);
    if (v != it->second.values.end()) ++*found, out.push_back(v->second);
  }
  if (*found != trials) out.clear();
  return out;
}

std::string TrialStore::shard_text(int index, int count) const {
  std::string out;
  for (const auto& [point, p] : points_) {
    Json cells = Json::array();
    for (std::size_t i = static_cast<std::size_t>(index); i < p.trials; i += static_cast<std::size_t>(count)) {
      const auto v = p.values.find(i);
      if (v == p.values.end()) throw std::logic_error("TrialStore::shard_text: a shard's trial was not run");
      cells.push_back(cell(v->second));
    }
    out +=
        Json{{"point", point}, {"shard", fmt::format("{}/{}", index, count)}, {"trials", p.trials}, {"values", cells}}
            .dump() +
        "\n";
  }
  return out;
}

void TrialStore::read_shard(std::string_view text, const std::string& source) {
  std::size_t line_no = 0, start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (line.empty()) continue;
    const std::string where = fmt::format("{}: line {}", source, line_no);
    const Json j = Json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("point") || !j["point"].is_string() || !j.contains("shard") ||
        !j["shard"].is_string() || !j.contains("trials") || !j["trials"].is_number_unsigned() ||
        !j.contains("values") || !j["values"].is_array())
      throw std::invalid_argument(
          fmt::format("{}: not a shard line (a JSON object with point, shard, trials and values)", where));
    const std::string shard = j["shard"].get<std::string>();
    int index = -1, count = 0;
    char tail = 0;
    if (std::sscanf(shard.c_str(), "%d/%d%c", &index, &count, &tail) != 2 || count < 1 || index < 0 || index >= count)
      throw std::invalid_argument(fmt::format("{}: shard = '{}': must be I/N with 0 <= I < N", where, shard));
    const auto trials = j["trials"].get<std::uint64_t>();
    if (trials > 10'000'000)
      throw std::invalid_argument(fmt::format("{}: trials = {}: at most 10000000", where, trials));
    const std::string point = j["point"].get<std::string>();
    const auto& values = j["values"];
    const std::size_t expected = shard_trials(trials, static_cast<std::size_t>(index), static_cast<std::size_t>(count));
    if (values.size() != expected)
      throw std::invalid_argument(fmt::format("{}: values: {} numbers, but shard {} of {} trials has {}", where,
                                              values.size(), shard, trials, expected));
    // The point's own description says what a trial can have reported: a number outside it (a
    // negative time, one past the run's end, a resource the scenario lacks) is a damaged file.
    PointTrials described;
    try {
      described = parse_point_trials(point, where + ": point");
      add_point(point, trials);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("{}: {}", where, e.what()));
    }
    const double duration = described.scenario.duration;
    const double resources = static_cast<double>(described.scenario.resources.size());
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (!values[k].is_string())
        throw std::invalid_argument(fmt::format("{}: values[{}]: not a number in cell form", where, k));
      const std::string& cell_text = values[k].get_ref<const std::string&>();
      double v = 0.0;
      if (cell_text == "inf" || cell_text == "-inf") {
        v = parse_cell(cell_text);
      } else {
        const auto [stop, ec] = std::from_chars(cell_text.data(), cell_text.data() + cell_text.size(), v);
        if (ec != std::errc{} || stop != cell_text.data() + cell_text.size() || !std::isfinite(v))
          throw std::invalid_argument(fmt::format("{}: values[{}] = '{}': not a number", where, k, cell_text));
      }
      std::string allowed;
      if (described.outcome == Outcome::chosen) {
        if (!(v >= -1.0 && v < resources && v == std::floor(v)))
          allowed = fmt::format("a chosen resource's index in [0, {}) or -1 for a tie", resources);
      } else {
        const double most = described.outcome == Outcome::adaptation_time ? duration - described.appears : duration;
        if (!(v == std::numeric_limits<double>::infinity() || (v >= 0.0 && v <= most)))
          allowed = fmt::format(
              "a time in [0, {}] s (the run's {}) or inf for a run that never reached it", most,
              described.outcome == Outcome::adaptation_time ? "duration after the target appears" : "duration");
      }
      if (!allowed.empty())
        throw std::invalid_argument(fmt::format(
            "{}: values[{}] = '{}': not a number this point's trials can report: {}", where, k, cell_text, allowed));
      add(point, static_cast<std::size_t>(index) + k * static_cast<std::size_t>(count), v, where);
    }
  }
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
