#include "ga/ask_tell.h"

#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace swarmtune::ga {

namespace {
// What the optimiser's objective throws when the AskTell is destroyed mid-run: it unwinds the
// optimiser (every family lets the objective's exceptions through) and is dropped at the top.
struct Cancelled {};
}  // namespace

// Everything the two threads share, under `mutex`. The batch is the objective call in progress.
struct AskTell::Shared {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<fitness::Candidate> batch;
  std::uint64_t round = 0;
  std::size_t first_ticket = 0;  // the ticket of batch[0]
  std::size_t next_ticket = 0;
  std::size_t asked = 0;  // batch[0, asked) handed out
  std::vector<std::optional<fitness::Evaluation>> told;
  std::size_t told_count = 0;
  bool waiting = false;  // the objective waits for the batch's values
  bool finished = false;
  bool cancelled = false;
  std::exception_ptr error;
  std::optional<OptimiserRun> run;
};

std::vector<std::size_t> AskTell::untold(const Shared& s) {
  std::vector<std::size_t> open;
  if (!s.waiting) return open;
  for (std::size_t i = 0; i < s.asked; ++i)
    if (!s.told[i]) open.push_back(s.first_ticket + i);
  return open;
}

AskTell::AskTell(Optimiser optimiser, OptimiseRequest request)
    : optimiser_(std::move(optimiser)), request_(std::move(request)), shared_(std::make_shared<Shared>()) {}

AskTell::~AskTell() {
  {
    const std::lock_guard lock(shared_->mutex);
    shared_->cancelled = true;
  }
  shared_->changed.notify_all();
  if (thread_.joinable()) thread_.join();
}

void AskTell::start() {
  const std::shared_ptr<Shared> s = shared_;
  const Objective objective = [s](std::span<const fitness::Candidate> candidates, std::uint64_t round) {
    const std::size_t n = candidates.size();
    if (n == 0) return std::vector<fitness::Evaluation>{};
    std::unique_lock lock(s->mutex);
    if (s->cancelled) throw Cancelled{};
    s->batch.assign(candidates.begin(), candidates.end());
    s->round = round;
    s->first_ticket = s->next_ticket;
    s->next_ticket += n;
    s->asked = 0;
    s->told.assign(n, std::nullopt);
    s->told_count = 0;
    s->waiting = true;
    s->changed.notify_all();
    s->changed.wait(lock, [&] { return s->cancelled || s->told_count == n; });
    s->waiting = false;
    if (s->cancelled) throw Cancelled{};
    std::vector<fitness::Evaluation> out;
    out.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      out.push_back(std::move(*s->told[i]));
      out.back().candidate = s->batch[i];
    }
    return out;
  };
  thread_ = std::thread([s, objective, optimiser = optimiser_, request = request_] {
    std::optional<OptimiserRun> run;
    std::exception_ptr error;
    try {
      run = optimiser.run(objective, request);
    } catch (const Cancelled&) {
    } catch (...) {
      error = std::current_exception();
    }
    {
      const std::lock_guard lock(s->mutex);
      s->run = std::move(run);
      s->error = error;
      s->finished = true;
      s->waiting = false;
    }
    s->changed.notify_all();
  });
}

std::optional<AskTell::Asked> AskTell::ask() {
  if (!thread_.joinable()) start();  // once: the thread is joined only by the destructor
  Shared& s = *shared_;
  std::unique_lock lock(s.mutex);
  s.changed.wait(lock, [&] { return s.finished || s.waiting; });
  if (s.waiting) {
    if (s.asked < s.batch.size()) {
      const std::size_t i = s.asked++;
      return Asked{s.first_ticket + i, s.batch[i], s.round};
    }
    const std::vector<std::size_t> open = untold(s);  // every point of the batch is asked here
    throw std::logic_error(fmt::format(
        "{}: the optimiser waits for the values of the {} point(s) asked and not yet told (ticket {}): tell "
        "them first (it asked for {} at once{})",
        optimiser_.name, open.size(), fmt::join(open, ", "), s.batch.size(),
        s.batch.size() > 1 ? ", and goes on from all of them" : ""));
  }
  if (s.error) std::rethrow_exception(s.error);
  return std::nullopt;
}

void AskTell::tell(std::size_t ticket, const fitness::Evaluation& evaluation) {
  Shared& s = *shared_;
  {
    const std::lock_guard lock(s.mutex);
    const bool in_batch = s.waiting && ticket >= s.first_ticket && ticket < s.first_ticket + s.asked;
    if (!in_batch || s.told[ticket - s.first_ticket])
      throw std::invalid_argument(fmt::format("ticket {}: not a point asked and not yet told", ticket));
    s.told[ticket - s.first_ticket] = evaluation;
    if (++s.told_count == s.batch.size()) s.waiting = false;  // ask() waits for the next batch
  }
  s.changed.notify_all();
}

std::vector<std::size_t> AskTell::outstanding() const {
  const std::lock_guard lock(shared_->mutex);
  return untold(*shared_);
}

const OptimiserRun* AskTell::run() const {
  const std::lock_guard lock(shared_->mutex);
  return shared_->finished && shared_->run ? &*shared_->run : nullptr;
}

}  // namespace swarmtune::ga
