#pragma once
// A journal of an optimiser's objective calls, so that a run that was stopped (Ctrl-C, kill -9, a
// lost node) resumes exactly: every optimiser here is deterministic given the answers it gets
// (ga/optimiser.h), so feeding it the journal's answers takes it back along the same path without
// simulating, and it carries on live from where the journal ends, giving the bytes of a run that
// never stopped.
//
// The file is JSON lines, one per call, appended and flushed before the call returns:
//   {"round": R, "candidates": [[θ, ρ, extra...], ...], "evaluations": [{...}, ...]}
// each evaluation holding what the optimisers and their logs read: valid, simulations, error and
// the overall fitness summary (fitness, n, s, d, c, T, trials, choices, ci_low, ci_high) and
// per-variant ones; not the trial records. A last line cut short (a kill mid-write) is dropped
// and recomputed; any other damaged line, or a replayed call that asks for other candidates or
// another round than the journal holds (a resume with other settings), is refused with an error
// naming the file and the line.

#include <cstddef>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ga/objective.h"

namespace swarmtune::ga {

class Journal {
 public:
  // `resume`: read what `path` holds and replay it; otherwise start it empty.
  Journal(std::string path, bool resume);
  // `live` behind the journal: replayed calls first, then live ones, each appended.
  Objective wrap(const Objective& live);
  std::size_t stored() const { return lines_.size(); }  // calls the file held at the start
  std::size_t replayed() const { return next_; }
  bool dropped_cut_line() const { return dropped_; }

 private:
  struct Call {
    std::uint64_t round = 0;
    nlohmann::json candidates;  // [[θ, ρ, extra...], ...] as the line holds them
    std::vector<fitness::Evaluation> evaluations;
  };
  std::string path_;
  std::vector<Call> lines_;
  std::size_t next_ = 0;
  bool dropped_ = false;
  std::ofstream out_;
};

}  // namespace swarmtune::ga
