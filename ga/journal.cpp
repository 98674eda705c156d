#include "ga/journal.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sim/io.h"

namespace swarmtune::ga {
namespace {

using Json = nlohmann::json;

// JSON has no NaN or infinity: such a number is written as null and read back as NaN (where the
// fitness code writes them: an invalid evaluation's fitness, the mean start of no choices).
Json number_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
double number_of(const Json& j, const char* key) {
  const Json& v = j.at(key);
  return v.is_null() ? std::nan("") : v.get<double>();
}

Json summary_json(const fitness::FitnessSummary& s) {
  return {{"fitness", number_or_null(s.fitness)},
          {"n", number_or_null(s.n)},
          {"s", number_or_null(s.s)},
          {"d", number_or_null(s.d)},
          {"c", number_or_null(s.c)},
          {"T", number_or_null(s.T)},
          {"trials", s.trials},
          {"choices", s.choices},
          {"ci_low", number_or_null(s.ci_low)},
          {"ci_high", number_or_null(s.ci_high)}};
}

fitness::FitnessSummary summary_of(const Json& j) {
  fitness::FitnessSummary s;
  s.fitness = number_of(j, "fitness");
  s.n = number_of(j, "n");
  s.s = number_of(j, "s");
  s.d = number_of(j, "d");
  s.c = number_of(j, "c");
  s.T = number_of(j, "T");
  s.trials = j.at("trials").get<int>();
  s.choices = j.at("choices").get<int>();
  s.ci_low = number_of(j, "ci_low");
  s.ci_high = number_of(j, "ci_high");
  return s;
}

Json candidate_json(const fitness::Candidate& c) {
  Json out = Json::array({c.theta, c.rho});
  for (const fitness::Setting& s : c.extra) out.push_back(s.value);
  return out;
}

}  // namespace

Journal::Journal(std::string path, bool resume) : path_(std::move(path)) {
  std::string kept;
  if (resume) {
    const std::string text = sim::read_file(path_);
    std::size_t start = 0;
    for (std::size_t number = 1; start < text.size(); ++number) {
      const std::size_t end = text.find('\n', start);
      if (end == std::string::npos) {  // cut short by a kill: recomputed
        dropped_ = true;
        break;
      }
      const std::string line = text.substr(start, end - start);
      try {
        const Json j = Json::parse(line);
        Call call;
        call.round = j.at("round").get<std::uint64_t>();
        const Json& points = j.at("candidates");
        const Json& scored = j.at("evaluations");
        if (!points.is_array() || !scored.is_array() || points.size() != scored.size())
          throw std::runtime_error("candidates and evaluations must be arrays of one length");
        for (std::size_t k = 0; k < points.size(); ++k) {
          const Json& p = points[k];
          if (!p.is_array() || p.size() < 2) throw std::runtime_error("a candidate is [theta, rho, ...]");
          for (const Json& value : p)
            if (!value.is_number()) throw std::runtime_error("a candidate is [theta, rho, ...], numbers");
          const Json& s = scored[k];
          fitness::Evaluation e;
          e.valid = s.at("valid").get<bool>();
          e.simulations = s.at("simulations").get<long>();
          e.error = s.at("error").get<std::string>();
          e.overall = summary_of(s.at("overall"));
          for (const Json& v : s.at("per_variant")) e.per_variant.push_back(summary_of(v));
          call.evaluations.push_back(std::move(e));
        }
        call.candidates = points;  // compared as written: candidate_json() of the request's
        lines_.push_back(std::move(call));
      } catch (const std::exception& e) {
        throw std::runtime_error(
            fmt::format("{}: line {} is damaged ({}); it cannot be replayed. Start afresh "
                        "with --replace",
                        path_, number, e.what()));
      }
      kept.append(line).append("\n");
      start = end + 1;
    }
  }
  // Rewritten to what is kept (a cut last line goes), then appended to.
  sim::write_file_atomic(path_, kept);
  out_.open(path_, std::ios::app | std::ios::binary);
  if (!out_) throw std::runtime_error(fmt::format("cannot append to {}", path_));
}

Objective Journal::wrap(const Objective& live) {
  return [this, live](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    if (next_ < lines_.size()) {
      const Call& call = lines_[next_];
      bool same = call.round == round && call.candidates.size() == candidates.size();
      for (std::size_t k = 0; same && k < candidates.size(); ++k)
        same = call.candidates[k] == candidate_json(candidates[k]);
      if (!same)
        throw std::runtime_error(fmt::format(
            "{}: line {} holds {} candidates on round {}, but the run now asks for {} on round {}{}: it was made "
            "with other settings; resume with the same ones, or start afresh with --replace",
            path_, next_ + 1, call.candidates.size(), call.round, candidates.size(), round,
            call.candidates.size() == candidates.size() && call.round == round ? " at other points" : ""));
      ++next_;
      std::vector<fitness::Evaluation> out = call.evaluations;
      for (std::size_t k = 0; k < out.size(); ++k) out[k].candidate = candidates[k];  // names and all
      return out;
    }
    std::vector<fitness::Evaluation> scored = live(candidates, round);
    Json line = {{"round", round}, {"candidates", Json::array()}, {"evaluations", Json::array()}};
    for (std::size_t k = 0; k < scored.size() && k < candidates.size(); ++k) {
      const fitness::Evaluation& e = scored[k];
      Json variants = Json::array();
      for (const fitness::FitnessSummary& v : e.per_variant) variants.push_back(summary_json(v));
      line["candidates"].push_back(candidate_json(candidates[k]));
      line["evaluations"].push_back({{"valid", e.valid},
                                     {"simulations", e.simulations},
                                     {"error", e.error},
                                     {"overall", summary_json(e.overall)},
                                     {"per_variant", variants}});
    }
    out_ << line.dump() << '\n' << std::flush;
    if (!out_) throw std::runtime_error(fmt::format("cannot append to {}", path_));
    return scored;
  };
}

}  // namespace swarmtune::ga
