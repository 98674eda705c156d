#include "fitness/evaluator.h"

#include <bit>
#include <cstdint>
#include <cmath>
#include <exception>
#include <stdexcept>

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

// ThreadSanitizer cannot see the ordering tbb::parallel_for gives, because Debian's libtbb is not
// built with it (its task queues are invisible). Under TSan only, state what parallel_for
// guarantees — everything before the call happens before every task, every task before the
// call returns — so that a real race between two tasks is still reported (.ci/tsan.supp).
#if defined(__SANITIZE_THREAD__)
#define SWARMTUNE_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define SWARMTUNE_TSAN 1
#endif
#endif
#ifdef SWARMTUNE_TSAN
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace swarmtune::fitness {

namespace {

inline void happens_before(void* sync) {
#ifdef SWARMTUNE_TSAN
  __tsan_release(sync);
#else
  (void)sync;
#endif
}
inline void happens_after(void* sync) {
#ifdef SWARMTUNE_TSAN
  __tsan_acquire(sync);
#else
  (void)sync;
#endif
}

// Whether no value is NaN or ±∞, i.e. no exponent field is all ones. On the bit patterns:
// (bits & exponent) + 2^52 reaches bit 63 exactly when the exponent is 0x7ff, so an OR of those
// sums tells. and/add/or on 64-bit lanes vectorise with plain SSE2, and eight independent
// accumulators keep the loop from waiting on one chain: ≈ 2 µs for a paper-length trace, which
// this runs on every simulation.
bool all_finite(const std::vector<double>& values) {
  constexpr std::uint64_t exponent = 0x7ff0000000000000ULL, lowest_exponent_bit = 1ULL << 52;
  const double* v = values.data();
  const std::size_t n = values.size();
  std::uint64_t bad[8] = {};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)
    for (std::size_t k = 0; k < 8; ++k)
      bad[k] |= (std::bit_cast<std::uint64_t>(v[i + k]) & exponent) + lowest_exponent_bit;
  for (; i < n; ++i) bad[0] |= (std::bit_cast<std::uint64_t>(v[i]) & exponent) + lowest_exponent_bit;
  std::uint64_t any = 0;
  for (std::uint64_t b : bad) any |= b;
  return (any >> 63) == 0;
}

// A trace the fitness can trust: consistent shape, finite numbers. Returns what is wrong, or "".
std::string check_trace(const sim::OccupancyTrace& trace, const sim::Scenario& scenario) {
  if (trace.resources != static_cast<int>(scenario.resources.size()))
    return fmt::format("trace has {} resources, the scenario {}", trace.resources, scenario.resources.size());
  if (trace.counts.size() != trace.samples() * trace.columns())
    return fmt::format("trace has {} counts for {} samples × {} columns", trace.counts.size(), trace.samples(),
                       trace.columns());
  if (!std::isfinite(trace.duration)) return fmt::format("trace duration = {}", trace.duration);
  if (all_finite(trace.times) && all_finite(trace.counts)) return {};
  // Slow path, only for a bad trace: find the first offender for the message.
  for (std::size_t row = 0; row < trace.samples(); ++row) {
    if (!std::isfinite(trace.times[row])) return fmt::format("non-finite time {} at sample {}", trace.times[row], row);
    for (std::size_t col = 0; col < trace.columns(); ++col) {
      const double v = trace.counts[row * trace.columns() + col];
      if (!std::isfinite(v))
        return fmt::format("non-finite count {} at t = {} s, column {}", v, trace.times[row],
                           col == 0 ? std::string("outside") : fmt::format("r{}", col - 1));
    }
  }
  return {};
}

}  // namespace

void validate(const EvaluatorOptions& options) {
  if (options.threads < 0 || options.threads > 4096)
    throw std::invalid_argument(
        fmt::format("threads = {}: must be in [0, 4096] (0 = all hardware threads)", options.threads));
}

std::uint64_t trial_seed(std::uint64_t master, sim::Stream purpose, std::uint64_t round, std::size_t variant, int trial,
                         std::optional<std::size_t> candidate) {
  if (candidate)
    return sim::derive_seed(master,
                            {sim::stream_id(purpose), round, variant, static_cast<std::uint64_t>(trial), *candidate});
  return sim::derive_seed(master, {sim::stream_id(purpose), round, variant, static_cast<std::uint64_t>(trial)});
}

Evaluator::Evaluator(sim::Engine engine, Protocol protocol, EvaluatorOptions options)
    : engine_(std::move(engine)), protocol_(std::move(protocol)), options_(options) {
  if (!engine_) throw std::invalid_argument("evaluator: no engine given");
  validate(protocol_);
  validate(options_);
}

BatchPlan::BatchPlan(const Protocol& protocol, std::span<const Candidate> candidates, std::uint64_t seed,
                     std::uint64_t round, sim::Stream purpose)
    : protocol_(&protocol), candidates_(candidates.size()) {
  const std::size_t n_variants = protocol.variants.size();
  // first[v]: flat trial index of variant v's trial 0 within one candidate (variant-major).
  first_.assign(n_variants + 1, 0);
  for (std::size_t v = 0; v < n_variants; ++v)
    first_[v + 1] = first_[v] + static_cast<std::size_t>(protocol.variants[v].trials);
  const std::size_t per_candidate = first_[n_variants];
  const std::size_t jobs = candidates.size() * per_candidate;

  // One scenario per (candidate, variant): the variant's, with the candidate's θ and ρ.
  scenarios_.reserve(candidates.size() * n_variants);
  for (const Candidate& candidate : candidates) {
    shares_.push_back(candidate.extra.empty());
    for (const Variant& variant : protocol.variants) {
      scenarios_.push_back(variant.scenario);
      sim::Scenario& scenario = scenarios_.back();
      scenario.controller.theta = candidate.theta;
      scenario.controller.rho = candidate.rho;
      if (candidate.extra.empty()) continue;
      // Other parameters can make a scenario invalid (a decision period that is not a whole
      // number of control steps, an avoidance longer than the decision period): checked here
      // once, reported as an invalid evaluation.
      scenario_errors_.resize(scenarios_.size());
      try {
        for (const Setting& setting : candidate.extra) sim::apply_setting(scenario, setting.key, setting.value);
        sim::validate(scenario);
      } catch (const std::exception& e) {
        scenario_errors_.back() = fmt::format("the candidate's settings make an invalid scenario: {}", e.what());
      }
    }
  }
  scenario_errors_.resize(scenarios_.size());
  // Seeds depend only on indices, so the trial a slot holds never depends on the thread or rank.
  seeds_.resize(jobs);
  variant_of_.resize(per_candidate);
  for (std::size_t v = 0; v < n_variants; ++v)
    for (std::size_t t = first_[v]; t < first_[v + 1]; ++t) variant_of_[t] = v;
  for (std::size_t j = 0; j < jobs; ++j) {
    const std::size_t c = candidate_of(j), t = trial_of(j), v = variant_of_[t];
    const int trial = static_cast<int>(t - first_[v]);
    seeds_[j] = protocol.common_random_numbers ? trial_seed(seed, purpose, round, v, trial)
                                               : trial_seed(seed, purpose, round, v, trial, c);
  }
}

JobResult BatchPlan::run(const sim::Engine& engine, std::size_t j) const { return result_of(j, &engine, nullptr); }

JobResult BatchPlan::result_of(std::size_t j, const sim::Engine* engine, const sim::OccupancyTrace* given) const {
  const std::size_t t = trial_of(j), v = variant_of_[t], s = slot(j);
  const sim::Scenario& scenario = scenarios_[s];
  JobResult job;
  try {
    if (!scenario_errors_[s].empty()) throw std::invalid_argument(scenario_errors_[s]);
    const sim::OccupancyTrace trace = given ? *given : (*engine)(scenario, seeds_[j]);
    job.error = check_trace(trace, scenario);
    if (job.error.empty()) job.record = detect_choice(trace, protocol_->choice);
  } catch (const std::exception& e) {
    job.error = e.what();
  } catch (...) {
    job.error = "unknown exception";
  }
  if (!job.error.empty()) {
    job.error = fmt::format("variant {} trial {} (seed {:#018x}): {}", protocol_->variants[v].name, t - first_[v],
                            seeds_[j], job.error);
    job.record = TrialRecord{};
    job.record.run_duration = scenario.duration;
  }
  return job;
}

std::vector<std::vector<std::size_t>> BatchPlan::units(const sim::Engine& engine, std::size_t first,
                                                       std::size_t count) const {
  std::vector<std::vector<std::size_t>> out;
  const std::size_t per = per_candidate();
  // Under common random numbers trial t has one seed for every candidate, and candidates without
  // further settings differ only in θ and ρ there: one unit per trial, in the order first met.
  const bool share = engine.run_shared && protocol_->common_random_numbers && per > 0;
  std::vector<std::size_t> unit_of_trial(share ? per : 0, SIZE_MAX);
  for (std::size_t j = first; j < first + count; ++j) {
    const std::size_t t = trial_of(j);
    if (!share || !shares_[candidate_of(j)] || !scenario_errors_[slot(j)].empty()) {
      out.push_back({j});
    } else if (unit_of_trial[t] == SIZE_MAX) {
      unit_of_trial[t] = out.size();
      out.push_back({j});
    } else {
      out[unit_of_trial[t]].push_back(j);
    }
  }
  return out;
}

void BatchPlan::run_unit(const sim::Engine& engine, std::span<const std::size_t> unit, std::size_t first,
                         std::span<JobResult> out) const {
  if (unit.size() > 1) {
    std::vector<sim::LeaveRule> rules;
    rules.reserve(unit.size());
    for (std::size_t j : unit) {
      const sim::ControllerParams& ctl = scenarios_[slot(j)].controller;
      rules.push_back({ctl.theta, ctl.rho});
    }
    const std::size_t j0 = unit.front();
    std::vector<sim::OccupancyTrace> traces;
    try {
      traces = engine.run_shared(scenarios_[slot(j0)], seeds_[j0], rules);
    } catch (...) {
      traces.clear();  // one rule the engine refuses: run them one by one, each with its own message
    }
    if (traces.size() == unit.size()) {
      for (std::size_t k = 0; k < unit.size(); ++k) out[unit[k] - first] = result_of(unit[k], &engine, &traces[k]);
      return;
    }
  }
  for (std::size_t j : unit) out[j - first] = run(engine, j);
}

void run_units(std::size_t units, int threads, const std::function<bool()>& stop,
               const std::function<void(std::size_t)>& run, const std::function<void(std::size_t)>& skip) {
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  char spawned = 0, joined = 0;  // addresses for the TSan edges only
  happens_before(&spawned);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, units, 1), [&](const tbb::blocked_range<std::size_t>& range) {
      happens_after(&spawned);
      for (std::size_t u = range.begin(); u != range.end(); ++u) {
        if (stop && stop()) skip(u);
        else run(u);
      }
      happens_before(&joined);
    });
  });
  happens_after(&joined);
}

void BatchPlan::run_range(const sim::Engine& engine, std::size_t first, std::span<JobResult> out, int threads,
                          const std::function<bool()>& stop) const {
  const std::vector<std::vector<std::size_t>> work = units(engine, first, out.size());
  run_units(
      work.size(), threads, stop, [&](std::size_t u) { run_unit(engine, work[u], first, out); },
      [&](std::size_t u) {
        for (std::size_t j : work[u]) out[j - first].error = "stopped before it ran";
      });
}

std::vector<Evaluation> BatchPlan::reduce(std::span<const Candidate> candidates, std::vector<JobResult> results) const {
  // Reduction in a fixed order, on this thread.
  const std::size_t n_variants = protocol_->variants.size(), per = per_candidate();
  std::vector<Evaluation> out(candidates.size());
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    Evaluation& e = out[c];
    e.candidate = candidates[c];
    e.simulations = static_cast<long>(per);
    e.trials.reserve(per);
    std::vector<bool> failed(n_variants, false);
    for (std::size_t t = 0; t < per; ++t) {
      JobResult& job = results[this->job(c, t)];
      if (!job.error.empty()) {
        failed[variant_of_[t]] = true;
        if (e.valid) e.error = job.error;  // the first failure in trial order
        e.valid = false;
      }
      e.trials.push_back(std::move(job.record));
    }
    const std::span<const TrialRecord> all(e.trials);
    e.overall = paper_fitness(all);
    e.per_variant.reserve(n_variants);
    for (std::size_t v = 0; v < n_variants; ++v) {
      e.per_variant.push_back(paper_fitness(all.subspan(first_[v], first_[v + 1] - first_[v])));
      if (failed[v]) e.per_variant.back().fitness = e.per_variant.back().ci_low = e.per_variant.back().ci_high = 0.0;
    }
    // A failed simulation voids the genotype's score: a GA must not reward whatever made the
    // simulator fail, and a partial fitness over the trials that ran is not the protocol's.
    if (!e.valid) e.overall.fitness = e.overall.ci_low = e.overall.ci_high = 0.0;
  }
  return out;
}

std::vector<Evaluation> Evaluator::evaluate(std::span<const Candidate> candidates, std::uint64_t round,
                                            sim::Stream purpose) {
  const BatchPlan plan(protocol_, candidates, options_.seed, round, purpose);
  std::vector<JobResult> results;
  if (options_.distributor && plan.jobs() > 0) {
    if (protocol_toml_.empty()) protocol_toml_ = protocol_to_toml(protocol_);
    const Distributor::Batch batch{options_.engine, protocol_toml_, candidates,       options_.seed,
                                   round,           purpose,        options_.threads, options_.stop_requested};
    results = options_.distributor->run(batch, EngineJobs(plan, engine_));
  } else {
    results.resize(plan.jobs());
    plan.run_range(engine_, 0, results, options_.threads, options_.stop_requested);
    if (options_.stop_requested && options_.stop_requested()) throw Stopped();
  }
  simulations_ += static_cast<long>(plan.jobs());
  return plan.reduce(candidates, std::move(results));
}

Evaluation Evaluator::evaluate_one(const Candidate& candidate, std::uint64_t round, sim::Stream purpose) {
  return std::move(evaluate(std::span<const Candidate>(&candidate, 1), round, purpose).front());
}

}  // namespace swarmtune::fitness
