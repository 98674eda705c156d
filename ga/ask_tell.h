#pragma once
// Any optimiser of ga/optimiser.h driven from outside, one point at a time: ask() for a
// candidate, evaluate it anywhere (a Python callable, another process, by hand), tell() its
// evaluation. The optimisers call their objective (run(objective, request)); this inverts that
// control by running the optimiser on a thread of its own whose objective hands each batch out
// through ask() and waits until every point of the batch is told, so that one mechanism serves
// every family (the GA's batch is a generation's distinct genotypes; NLopt's and pagmo2's is
// one point). The optimiser's thread never calls back into the caller: it only waits.
//
// Deterministic: the optimiser sees the same batches and the same values in the same order
// whatever the timing, so one seed and the same told values give the same points, and the points
// a loop of ask/evaluate/tell gives are those run(objective, request) evaluates with that
// objective.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "fitness/evaluator.h"
#include "ga/optimiser.h"

namespace swarmtune::ga {

class AskTell {
 public:
  // Nothing runs until the first ask(). The request's budget bounds the run as in run().
  AskTell(Optimiser optimiser, OptimiseRequest request);
  // Stops the optimiser's thread (its objective throws, the run ends) and joins it.
  ~AskTell();
  AskTell(const AskTell&) = delete;
  AskTell& operator=(const AskTell&) = delete;

  struct Asked {
    std::size_t ticket = 0;  // 0, 1, 2, ... in the order the optimiser asked for them
    fitness::Candidate candidate;
    std::uint64_t round = 0;  // the round the optimiser evaluates it on (ga/objective.h)
  };
  // The next point of the optimiser's current batch; nullopt once the run is over (its budget
  // spent, or it stopped on its own). Rethrows what the optimiser threw. Throws std::logic_error
  // when every point of the batch has been asked and some are not yet told: the optimiser cannot
  // go on without them (a GA generation is bred from the whole of it).
  std::optional<Asked> ask();
  // The evaluation of an asked point. Throws std::invalid_argument for a ticket that is not
  // asked and untold.
  void tell(std::size_t ticket, const fitness::Evaluation& evaluation);
  // Asked and not yet told, in ticket order.
  std::vector<std::size_t> outstanding() const;
  // The optimiser's own record (its log, phases and stops) once the run is over; nullptr before.
  const OptimiserRun* run() const;

 private:
  struct Shared;
  void start();
  // The tickets of the batch's points asked and not yet told (`s.mutex` held).
  static std::vector<std::size_t> untold(const Shared& s);

  Optimiser optimiser_;
  OptimiseRequest request_;
  std::shared_ptr<Shared> shared_;
  std::thread thread_;
};

}  // namespace swarmtune::ga
