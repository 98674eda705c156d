#include "fitness/choice.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace swarmtune::fitness {

namespace {

struct Episode {
  int resource = -1;
  double start = 0.0;     // s
  double duration = 0.0;  // s
};

// Whether `candidate` beats `best` under the rule. Candidates arrive sorted by start time (then
// resource index): longest keeps the earliest of equally long episodes, last the latest start.
bool better(const Episode& candidate, const Episode& best, EpisodeRule rule) {
  if (best.resource < 0) return true;
  switch (rule) {
    case EpisodeRule::longest: return candidate.duration > best.duration;
    case EpisodeRule::first: return candidate.start < best.start;
    case EpisodeRule::last: return candidate.start >= best.start;
  }
  return false;
}

}  // namespace

std::string to_string(EpisodeRule rule) {
  switch (rule) {
    case EpisodeRule::longest: return "longest";
    case EpisodeRule::first: return "first";
    case EpisodeRule::last: return "last";
  }
  return fmt::format("EpisodeRule({})", static_cast<int>(rule));
}

EpisodeRule parse_episode_rule(std::string_view text, const std::string& field) {
  if (text == "longest") return EpisodeRule::longest;
  if (text == "first") return EpisodeRule::first;
  if (text == "last") return EpisodeRule::last;
  throw std::invalid_argument(fmt::format("{} = \"{}\": must be \"longest\", \"first\" or \"last\"", field, text));
}

void validate(const ChoiceRule& rule) {
  // quorum·N is strictly exceeded, so quorum ≥ 1 could never be met; quorum 0 would count a
  // single robot as a collective choice.
  if (!std::isfinite(rule.quorum) || rule.quorum <= 0.0 || rule.quorum >= 1.0)
    throw std::invalid_argument(
        fmt::format("choice.quorum = {}: must be a fraction of the robots in (0, 1)", rule.quorum));
  switch (rule.episode) {
    case EpisodeRule::longest:
    case EpisodeRule::first:
    case EpisodeRule::last: return;
  }
  throw std::invalid_argument(
      fmt::format("choice.episode = {}: must be longest, first or last", to_string(rule.episode)));
}

// An episode of resource i is a maximal run of consecutive samples a..b in which i holds more than
// quorum·N robots. Sample k stands for the interval [t_k, t_{k+1}) (the last one for [t_last, T]),
// so the episode starts at s = t_a and lasts d = t_{b+1} − t_a, or T − t_a when it is still on at
// the last sample. With samples at 0, 1, ..., T a group that holds the quorum from t = 100 to the
// end has d = T − 100, and one that holds it for a single sample has d = one sample period.
// Before a resource appears (appears_at) it cannot hold a quorum whatever the trace says. With
// quorum ≥ 0.5 at most one resource can hold it at a time; with a lower quorum episodes of two
// resources may overlap and each is a candidate on its own.
TrialRecord detect_choice(const sim::OccupancyTrace& trace, const ChoiceRule& rule) {
  assert(trace.counts.size() == trace.samples() * trace.columns());
  TrialRecord record;
  record.run_duration = trace.duration;
  const std::size_t samples = trace.samples();
  const std::size_t columns = trace.columns();
  if (samples == 0) {
    record.final_counts.assign(columns, 0.0);
    return record;
  }
  record.final_counts.assign(trace.counts.end() - static_cast<std::ptrdiff_t>(columns), trace.counts.end());

  const double threshold = rule.quorum * static_cast<double>(trace.robots);
  // The end of the run: T, or the last sample if a trace runs past its stated duration.
  const double end_time = std::max(trace.duration, trace.times.back());
  const double* times = trace.times.data();

  // Every episode of every resource: one strided pass down each resource's column.
  std::vector<Episode> episodes;
  for (int r = 0; r < trace.resources; ++r) {
    const auto ri = static_cast<std::size_t>(r);
    const double appears = ri < trace.appears_at.size() ? trace.appears_at[ri] : 0.0;
    std::size_t row = 0;
    while (row < samples && times[row] < appears) ++row;
    const double* counts = trace.counts.data();
    std::size_t at = row * columns + 1 + ri;  // index of (row, resource r) in counts
    std::size_t begin = samples;              // start row of the open episode; samples = none open
    bool open = false;
    // One compare and one well-predicted branch per sample: only transitions do any work.
    for (; row < samples; ++row, at += columns) {
      if ((counts[at] > threshold) == open) continue;
      if (!open) {
        begin = row;
      } else {
        episodes.push_back({r, times[begin], times[row] - times[begin]});
        begin = samples;
      }
      open = !open;
    }
    if (begin != samples) episodes.push_back({r, times[begin], end_time - times[begin]});
  }
  record.episodes = static_cast<int>(episodes.size());
  // By start, then resource index, so that "strictly better" keeps the earliest on ties.
  std::sort(episodes.begin(), episodes.end(), [](const Episode& a, const Episode& b) {
    return a.start != b.start ? a.start < b.start : a.resource < b.resource;
  });
  Episode best;
  for (const Episode& episode : episodes)
    if (better(episode, best, rule.episode)) best = episode;

  if (best.resource >= 0) {
    record.chosen = best.resource;
    record.start = best.start;
    record.duration = best.duration;
    record.target = best.resource == trace.target;
  }
  return record;
}

namespace {
double appears_at(const sim::OccupancyTrace& trace, int resource) {
  const auto i = static_cast<std::size_t>(resource);
  return i < trace.appears_at.size() ? trace.appears_at[i] : 0.0;
}
}  // namespace

std::optional<double> first_time_above(const sim::OccupancyTrace& trace, int resource, double quorum) {
  assert(resource >= 0 && resource < trace.resources);
  const double threshold = quorum * static_cast<double>(trace.robots);
  const double appears = appears_at(trace, resource);
  for (std::size_t row = 0; row < trace.samples(); ++row)
    if (trace.times[row] >= appears && trace.on(row, resource) > threshold) return trace.times[row];
  return std::nullopt;
}

std::optional<double> first_time_more(const sim::OccupancyTrace& trace, int a, int b) {
  assert(a >= 0 && a < trace.resources && b >= 0 && b < trace.resources);
  const double appears = std::max(appears_at(trace, a), appears_at(trace, b));
  for (std::size_t row = 0; row < trace.samples(); ++row)
    if (trace.times[row] >= appears && trace.on(row, a) > trace.on(row, b)) return trace.times[row];
  return std::nullopt;
}

}  // namespace swarmtune::fitness
