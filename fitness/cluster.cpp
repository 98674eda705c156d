#include "fitness/cluster.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#ifdef SWARMTUNE_HAVE_MPI
#include <mpi.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <functional>
#include <iostream>
#include <mutex>
#include <optional>
#include <stop_token>
#include <thread>
#include <vector>

#include "fitness/protocol.h"
#include "fitness/wire.h"
#endif

namespace swarmtune::fitness {

namespace {

// The launchers' own variables: Open MPI's mpirun, and PMI/PMIx as Slurm's srun sets them.
int launched_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"})
    if (const char* v = std::getenv(name)) return std::atoi(v);
  if (std::getenv("PMIX_RANK") || std::getenv("PMI_RANK")) return 2;  // size unknown: ask MPI
  return 0;
}

}  // namespace

#ifndef SWARMTUNE_HAVE_MPI

struct Cluster::State {};

Cluster::Cluster(int&, char**&) {
  if (launched_size() > 1)
    throw std::runtime_error(
        "started by an MPI launcher with several ranks, but this swarmtune was built without MPI "
        "(CMake found no MPI, or SWARMTUNE_MPI=OFF; install libopenmpi-dev and rebuild), so every rank would run the "
        "whole command; run it without mpirun, or rebuild");
}
Cluster::~Cluster() = default;
Distributor* Cluster::distributor() { return nullptr; }
Cluster::Traffic Cluster::traffic() const { return {}; }
int Cluster::serve(const EngineFactory&, const JobKinds&) { return 0; }

#else

namespace {

enum Tag : int { kContext = 1, kBatch = 2, kWork = 3, kStop = 4, kResults = 5, kFailed = 6, kAlive = 7, kCancel = 8 };

// A worker running a chunk says it is alive this often, from a thread of its own, so that rank 0
// can tell a rank that is computing from one that is stopped (SIGSTOP, a suspended node) or hung:
// one that holds work and has sent nothing for the time-out ends the job with an error naming it.
constexpr std::chrono::milliseconds kHeartbeat(500);
constexpr std::chrono::milliseconds kPoll(50);  // how often a running worker looks for a cancel
constexpr double kDefaultTimeout = 300.0;       // s; SWARMTUNE_MPI_TIMEOUT overrides it
constexpr double kMinTimeout = 2.0, kMaxTimeout = 7 * 86400.0;

void check_size(const wire::Bytes& bytes) {
  if (bytes.size() > static_cast<std::size_t>(INT_MAX))
    throw std::runtime_error(fmt::format("MPI message of {} bytes: more than one send takes", bytes.size()));
}

void send(const wire::Bytes& bytes, int to, int tag) {
  check_size(bytes);
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD);
}

// How a rank waits for MPI without a blocking call (Open MPI's spin a core, which a rank's own
// simulation threads, and oversubscribed other ranks, need): a sleep that grows from 10 µs to
// 1 ms while nothing happens, so a busy exchange answers within microseconds and an idle rank
// costs next to nothing.
class Backoff {
 public:
  void wait() {
    std::this_thread::sleep_for(pause_);
    pause_ = std::min(pause_ * 2, std::chrono::microseconds(1000));
  }

 private:
  std::chrono::microseconds pause_{10};
};

// The one error for a rank caught silent, whichever wait caught it: "rank 1 has not answered for
// 3 s (while holding jobs [0, 107) of batch 1): it is stopped or hung (...)".
std::runtime_error silent_rank(int rank, double seconds, const std::string& doing, double timeout) {
  return std::runtime_error(
      fmt::format("rank {} has not answered for {:.0f} s ({}): it is stopped or hung (SWARMTUNE_MPI_TIMEOUT = {} s); "
                  "ending the job (a run folder resumes with --resume)",
                  rank, seconds, doing, timeout));
}

// A send that gives up after `timeout` seconds: a message past the eager limit waits for its
// receiver, and a stopped receiver would hold rank 0 forever. Throws naming the rank.
void send_within(const wire::Bytes& bytes, int to, int tag, double timeout) {
  check_size(bytes);
  MPI_Request request = MPI_REQUEST_NULL;
  MPI_Isend(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD, &request);
  const auto start = std::chrono::steady_clock::now();
  Backoff backoff;
  for (;;) {
    int done = 0;
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (waited > timeout)
      throw silent_rank(to, waited, fmt::format("a message of {} bytes not taken", bytes.size()), timeout);
    backoff.wait();
  }
}

struct Message {
  int from = -1, tag = 0;
  wire::Bytes bytes;
};

// The next message from `source` (MPI_ANY_SOURCE for any), waiting by probing and backing off
// rather than in a blocking receive.
//
// `idle` (if given) runs between probes; rank 0's checks the workers' time-outs there and throws
// to give up.
Message receive(int source, const std::function<void()>& idle = {}) {
  Backoff backoff;
  for (;;) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      int count = 0;
      MPI_Get_count(&status, MPI_BYTE, &count);
      Message m{status.MPI_SOURCE, status.MPI_TAG, wire::Bytes(static_cast<std::size_t>(count))};
      MPI_Recv(m.bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      return m;
    }
    if (idle) idle();
    backoff.wait();
  }
}

// The time-out from SWARMTUNE_MPI_TIMEOUT (seconds), or the default; throws naming the variable
// for a value that is not a number in range.
double timeout_from_environment() {
  const char* text = std::getenv("SWARMTUNE_MPI_TIMEOUT");
  if (!text) return kDefaultTimeout;
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(value) || value < kMinTimeout || value > kMaxTimeout)
    throw std::invalid_argument(fmt::format(
        "SWARMTUNE_MPI_TIMEOUT = '{}': must be a number of seconds in [{}, {}] (how long a worker rank that "
        "holds work may send nothing before the job is ended; default {})",
        text, kMinTimeout, kMaxTimeout, kDefaultTimeout));
  return value;
}

int hardware_threads() { return tbb::this_task_arena::max_concurrency(); }

// On a worker: whether rank 0 has cancelled `batch` (a waiting kCancel is taken either way; one
// for an earlier batch is stale and only dropped).
bool take_cancel(std::uint64_t batch) {
  bool ours = false;
  for (;;) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(0, kCancel, MPI_COMM_WORLD, &flag, &status);
    if (!flag) return ours;
    int count = 0;
    MPI_Get_count(&status, MPI_BYTE, &count);
    wire::Bytes bytes(static_cast<std::size_t>(count));
    MPI_Recv(bytes.data(), count, MPI_BYTE, 0, kCancel, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (wire::decode_work(bytes).batch == batch) ours = true;
  }
}

// Rank 0's side: one batch on the cluster at a time (a mutex; concurrent evaluate() calls, as
// compare makes, take turns, each batch still spread over every rank).
class MpiDistributor final : public Distributor {
 public:
  MpiDistributor(int size, std::vector<int> hardware, double timeout)
      : size_(size),
        timeout_(timeout),
        hardware_(std::move(hardware)),
        context_(static_cast<std::size_t>(size)),
        batch_(static_cast<std::size_t>(size), 0) {}

  std::vector<JobResult> run(const Batch& batch, const Jobs& plan) override {
    std::lock_guard lock(mutex_);
    const std::uint64_t id = ++last_batch_;
    const std::size_t jobs = plan.jobs();
    std::vector<JobResult> results(jobs);
    const wire::Context context{batch.engine, batch.protocol_toml, batch.threads};
    const wire::Bytes context_bytes = wire::encode(context);
    const std::string context_key(reinterpret_cast<const char*>(context_bytes.data()), context_bytes.size());
    const wire::Bytes batch_bytes =
        wire::encode(wire::Batch{id, batch.seed, batch.round, sim::stream_id(batch.purpose),
                                 std::vector<Candidate>(batch.candidates.begin(), batch.candidates.end())});

    std::vector<std::size_t> threads(static_cast<std::size_t>(size_));
    std::size_t all_threads = 0;
    for (int r = 0; r < size_; ++r)
      all_threads += threads[static_cast<std::size_t>(r)] = static_cast<std::size_t>(
          batch.threads > 0 ? batch.threads : std::max(1, hardware_[static_cast<std::size_t>(r)]));

    // Guided chunks of whole trials (jobs are numbered trial-major, so a trial is the batch's
    // candidates side by side, which share one run): a rank gets its share of half of the trials
    // left, at least one per thread, so chunks shrink towards the end and the last ones finish
    // together.
    const std::size_t per_trial = std::max<std::size_t>(1, plan.jobs_per_trial());
    std::mutex take_mutex;
    std::size_t next = 0;
    bool stop = false;
    const auto take = [&](int r) -> std::pair<std::size_t, std::size_t> {
      std::lock_guard guard(take_mutex);
      const std::size_t left = (jobs - next) / per_trial, t = threads[static_cast<std::size_t>(r)];
      if (stop || left == 0) return {next, 0};
      const std::size_t share = (left * t + 2 * all_threads - 1) / (2 * all_threads);
      const std::size_t count = std::min(left, std::max(t, share)) * per_trial;
      const std::size_t first = next;
      next += count;
      return {first, count};
    };
    const auto halt = [&] {
      std::lock_guard guard(take_mutex);
      stop = true;
    };

    std::exception_ptr local_error;
    std::optional<std::jthread> local;
    std::vector<std::optional<std::pair<std::size_t, std::size_t> > > in_flight(static_cast<std::size_t>(size_));
    using Clock = std::chrono::steady_clock;
    std::vector<Clock::time_point> heard(static_cast<std::size_t>(size_));  // last message, or hand-out
    const auto check_silence = [&] {
      const Clock::time_point now = Clock::now();
      for (int w = 1; w < size_; ++w) {
        const auto k = static_cast<std::size_t>(w);
        const double silent = std::chrono::duration<double>(now - heard[k]).count();
        if (in_flight[k] && silent > timeout_)
          throw silent_rank(w, silent,
                            fmt::format("while holding jobs [{}, {}) of batch {}", in_flight[k]->first,
                                        in_flight[k]->first + in_flight[k]->second, id),
                            timeout_);
      }
    };
    int outstanding = 0;
    std::string failure;
    // A stop request (SIGTERM): hand out nothing more and cancel what the workers hold; each
    // still answers (results, or a failure saying it was cancelled), so no message is left in
    // flight when run() throws Stopped.
    bool cancelling = false;
    const auto cancel_if_asked = [&] {
      if (cancelling || !batch.stop_requested || !batch.stop_requested()) return;
      cancelling = true;
      halt();
      const wire::Bytes cancel = wire::encode(wire::Work{id, 0, 0});
      for (int w = 1; w < size_; ++w)
        if (in_flight[static_cast<std::size_t>(w)]) {
          send_within(cancel, w, kCancel, timeout_);
          count_sent(cancel.size());
        }
    };
    const auto between_messages = [&] {
      check_silence();
      cancel_if_asked();
    };
    try {
      const auto hand_out = [&](int w) {
        const auto [first, count] = take(w);
        if (count == 0) return;
        const auto k = static_cast<std::size_t>(w);
        if (context_[k] != context_key) {
          send_within(context_bytes, w, kContext, timeout_);
          context_[k] = context_key;
          count_sent(context_bytes.size());
        }
        if (batch_[k] != id) {
          send_within(batch_bytes, w, kBatch, timeout_);
          batch_[k] = id;
          count_sent(batch_bytes.size());
        }
        const wire::Bytes work = wire::encode(wire::Work{id, first, count});
        send_within(work, w, kWork, timeout_);
        count_sent(work.size());
        traffic_.jobs_remote += count;
        in_flight[k] = {first, count};
        heard[k] = Clock::now();
        ++outstanding;
      };
      // The workers' first chunks, then rank 0's own share on its own threads while this
      // thread talks to the workers.
      for (int w = 1; w < size_; ++w) hand_out(w);
      local.emplace([&] {
        try {
          for (auto [first, count] = take(0); count > 0; std::tie(first, count) = take(0))
            plan.run_range(first, std::span(results).subspan(first, count), batch.threads, batch.stop_requested);
        } catch (...) {
          local_error = std::current_exception();
          halt();
        }
      });
      while (outstanding > 0) {
        Message m = receive(MPI_ANY_SOURCE, between_messages);
        const auto k = static_cast<std::size_t>(m.from);
        heard[k] = Clock::now();
        if (m.tag == kAlive) {
          ++traffic_.heartbeats;
          continue;
        }
        traffic_.bytes_received += m.bytes.size();
        ++traffic_.messages;
        if (m.tag != kResults && m.tag != kFailed)
          throw std::runtime_error(fmt::format("rank {} sent an unexpected message (tag {})", m.from, m.tag));
        if (!in_flight[k]) throw std::runtime_error(fmt::format("rank {} answered work it was not given", m.from));
        const auto [first, count] = *in_flight[k];
        in_flight[k].reset();
        --outstanding;
        if (m.tag == kFailed) {
          if (failure.empty() && !cancelling)
            failure = fmt::format("MPI rank {}: {}", m.from, wire::decode_text(m.bytes));
          halt();
          continue;
        }
        wire::Results r = wire::decode_results(m.bytes);
        if (r.batch != id || r.first != first || r.jobs.size() != count)
          throw std::runtime_error(
              fmt::format("rank {} sent results for jobs [{}, {}) of batch {}, not [{}, {}) of batch {}", m.from,
                          r.first, r.first + r.jobs.size(), r.batch, first, first + count, id));
        std::move(r.jobs.begin(), r.jobs.end(), results.begin() + static_cast<std::ptrdiff_t>(first));
        hand_out(m.from);
      }
    } catch (const std::exception& e) {
      // The exchange itself broke: messages may still be in flight, so no clean way back.
      halt();
      if (local) local->join();
      std::cerr << "swarmtune: error: MPI exchange on rank 0: " << e.what() << std::endl;
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
    local->join();
    traffic_.jobs += jobs;
    if (local_error) std::rethrow_exception(local_error);
    if (!failure.empty()) throw std::runtime_error(failure);
    if (cancelling || (batch.stop_requested && batch.stop_requested())) throw Stopped();
    return results;
  }

  Cluster::Traffic traffic() {
    std::lock_guard lock(mutex_);
    return traffic_;
  }

  std::uint64_t jobs_remote() override { return traffic().jobs_remote; }

  void stop_workers() {
    std::lock_guard lock(mutex_);
    for (int w = 1; w < size_; ++w) send({}, w, kStop);
  }

 private:
  std::mutex mutex_;
  int size_;
  double timeout_;                    // s a rank holding work may stay silent
  std::vector<int> hardware_;         // per rank: threads when a batch says 0
  std::vector<std::string> context_;  // per rank: the context it holds (encoded)
  std::vector<std::uint64_t> batch_;  // per rank: the batch it holds
  std::uint64_t last_batch_ = 0;
  Cluster::Traffic traffic_;

  void count_sent(std::size_t bytes) {
    traffic_.bytes_sent += bytes;
    ++traffic_.messages;
  }
};

// A simulator batch as a worker holds it: the plan and the engine it runs on.
struct WorkerBatch final : Jobs {
  BatchPlan plan;
  EngineJobs on_engine;
  WorkerBatch(const Protocol& protocol, const sim::Engine& engine, const wire::Batch& b)
      : plan(protocol, b.candidates, b.seed, b.round, static_cast<sim::Stream>(b.purpose)), on_engine(plan, engine) {}
  std::size_t jobs() const override { return on_engine.jobs(); }
  std::size_t jobs_per_trial() const override { return on_engine.jobs_per_trial(); }
  void run_range(std::size_t first, std::span<JobResult> out, int threads,
                 const std::function<bool()>& stop) const override {
    on_engine.run_range(first, out, threads, stop);
  }
};

// What a worker holds between messages.
struct WorkerState {
  wire::Context context;
  std::unique_ptr<Protocol> protocol;  // a simulator engine's (none for a program)
  sim::Engine engine;
  std::string context_error;  // why the context could not be used, or ""
  std::uint64_t batch = 0;
  std::unique_ptr<Jobs> plan;
  std::string batch_error;
};

}  // namespace

struct Cluster::State {
  std::unique_ptr<MpiDistributor> distributor;
};

Cluster::Cluster(int& argc, char**& argv) {
  if (launched_size() == 0) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  state_ = std::make_unique<State>();
  if (size_ > 1 && provided < MPI_THREAD_SERIALIZED) {
    if (rank_ == 0)
      std::cerr << "swarmtune: error: this MPI offers no MPI_THREAD_SERIALIZED (rank 0 talks to "
                   "the workers from a thread of its own)"
                << std::endl;
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  // Every rank's thread count, for the chunk sizes of a batch that asks for all of them.
  int mine = hardware_threads();
  std::vector<int> hardware(static_cast<std::size_t>(size_));
  MPI_Gather(&mine, 1, MPI_INT, hardware.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (rank_ == 0 && size_ > 1) {
    double timeout = kDefaultTimeout;
    try {
      timeout = timeout_from_environment();
    } catch (const std::exception& e) {
      std::cerr << "swarmtune: error: " << e.what() << std::endl;
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
    state_->distributor = std::make_unique<MpiDistributor>(size_, std::move(hardware), timeout);
  }
}

Cluster::~Cluster() {
  if (!state_) return;
  if (state_->distributor) state_->distributor->stop_workers();
  MPI_Finalize();
}

Distributor* Cluster::distributor() { return state_ ? state_->distributor.get() : nullptr; }

Cluster::Traffic Cluster::traffic() const {
  return state_ && state_->distributor ? state_->distributor->traffic() : Traffic{};
}

int Cluster::serve(const EngineFactory& make_engine, const JobKinds& kinds) {
  if (!is_worker()) return 0;
  WorkerState s;
  for (;;) {
    const Message m = receive(0);
    switch (m.tag) {
      case kStop: return 0;
      case kContext:
        s.plan.reset();
        s.batch = 0;
        s.protocol.reset();
        s.context_error.clear();
        try {
          s.context = wire::decode_context(m.bytes);
          if (kinds.contains(s.context.engine)) {
            // made per batch
          } else if (s.context.engine == kProgramJobs || s.context.engine == kPointJobs) {
            throw std::runtime_error(
                fmt::format("this binary's workers cannot run batches of kind '{}'", s.context.engine));
          } else {
            s.protocol =
                std::make_unique<Protocol>(parse_protocol(s.context.protocol_toml, "the protocol rank 0 sent"));
            s.engine = make_engine(s.context.engine);
          }
        } catch (const std::exception& e) {
          s.context_error = e.what();
        }
        break;
      case kBatch:
        s.plan.reset();
        s.batch_error.clear();
        try {
          const wire::Batch b = wire::decode_batch(m.bytes);
          s.batch = b.id;
          if (s.context_error.empty()) {
            if (const auto kind = kinds.find(s.context.engine); kind != kinds.end()) {
              s.plan = kind->second(s.context.protocol_toml, b.candidates, b.seed, b.round,
                                    static_cast<sim::Stream>(b.purpose));
            } else {
              if (!s.protocol) throw std::runtime_error("a batch came before any protocol");
              s.plan = std::make_unique<WorkerBatch>(*s.protocol, s.engine, b);
            }
          }
        } catch (const std::exception& e) {
          s.batch_error = e.what();
        }
        break;
      case kWork: {
        std::string error = !s.context_error.empty() ? s.context_error : s.batch_error;
        try {
          const wire::Work w = wire::decode_work(m.bytes);
          if (error.empty() && (!s.plan || w.batch != s.batch))
            error = fmt::format("work for batch {}, but batch {} is loaded", w.batch, s.batch);
          if (error.empty() && (w.first > s.plan->jobs() || w.count > s.plan->jobs() - w.first))
            error = fmt::format("jobs [{}, {}) of a batch of {}", w.first, w.first + w.count, s.plan->jobs());
          if (error.empty()) {
            wire::Results r{w.batch, w.first, std::vector<JobResult>(w.count)};
            std::atomic<bool> cancelled = false;
            {
              // The only MPI caller while the chunk runs (this thread is inside run_range); joined
              // before the results go, so calls stay serialised. It says the rank is alive and
              // looks for rank 0's cancel of this batch.
              const std::jthread alive([&, batch = w.batch](std::stop_token stop) {
                std::mutex quiet;
                std::condition_variable_any wake;
                std::unique_lock lock(quiet);
                auto next_beat = std::chrono::steady_clock::now() + kHeartbeat;
                for (;;) {
                  wake.wait_for(lock, stop, kPoll, [] { return false; });
                  if (stop.stop_requested()) return;
                  if (take_cancel(batch)) cancelled = true;
                  if (std::chrono::steady_clock::now() >= next_beat) {
                    send({}, 0, kAlive);
                    next_beat += kHeartbeat;
                  }
                }
              });
              s.plan->run_range(w.first, r.jobs, s.context.threads, [&] { return cancelled.load(); });
            }
            if (cancelled || take_cancel(w.batch)) {
              send(wire::encode_text("cancelled by rank 0"), 0, kFailed);
              break;
            }
            send(wire::encode(r), 0, kResults);
            break;
          }
        } catch (const std::exception& e) {
          error = e.what();
        }
        send(wire::encode_text(error), 0, kFailed);
        break;
      }
      case kCancel: break;  // for a chunk that had already finished: nothing to cancel
      default:
        std::cerr << fmt::format("swarmtune: error: MPI rank {}: unexpected message (tag {}) from rank 0", rank_, m.tag)
                  << std::endl;
        MPI_Abort(MPI_COMM_WORLD, 2);
    }
  }
}

#endif

}  // namespace swarmtune::fitness
