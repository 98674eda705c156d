#include "fitness/evaluator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <span>
#include <mutex>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/protocols.h"
#include "tests/support/traces.h"

#include "sim/world.h"

namespace swarmtune::fitness {
namespace {

// Two variants of a small setup (6 robots, 600 s, sampled every 5 s), 6 + 4 trials.
Protocol small_protocol(bool common_random_numbers = true) { return test::small_protocol(common_random_numbers, 6, 4); }

// A stand-in for the simulator: a deterministic function of (scenario, seed). Each robot hops
// between outside and the resources; it joins resource i with a probability ∝ its radius and
// leaves with the paper's Q = θ / (1 + ρ·D²), D the resource's share of the group. With ρ large
// the group gathers; with ρ small it stays spread. Not physics, just a plausible trace.
sim::OccupancyTrace fake_engine(const sim::Scenario& s, std::uint64_t seed) {
  sim::Rng rng(seed);
  sim::OccupancyTrace trace = swarmtune::test::trace_header(s);
  std::vector<int> where(static_cast<std::size_t>(s.robots), -1);  // -1 = outside
  const auto samples = static_cast<long>(s.duration / s.sample_period);
  std::vector<double> on(s.resources.size());
  for (long k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * s.sample_period;
    std::fill(on.begin(), on.end(), 0.0);
    for (int w : where)
      if (w >= 0) on[static_cast<std::size_t>(w)] += 1.0;
    for (int& w : where) {
      if (w < 0) {
        const auto i = static_cast<std::size_t>(rng.below(s.resources.size()));
        if (t >= s.resources[i].appears_at && rng.bernoulli(0.1 * s.resources[i].radius / 0.25))
          w = static_cast<int>(i);
      } else {
        const double D = on[static_cast<std::size_t>(w)] / s.robots;
        const double q = s.controller.theta / (1.0 + s.controller.rho * D * D);
        if (rng.bernoulli(q * s.sample_period / s.controller.decision_period)) w = -1;
      }
    }
    trace.times.push_back(t);
    std::fill(on.begin(), on.end(), 0.0);
    double outside = 0;
    for (int w : where) (w >= 0 ? on[static_cast<std::size_t>(w)] : outside) += 1.0;
    trace.counts.push_back(outside);
    trace.counts.insert(trace.counts.end(), on.begin(), on.end());
  }
  return trace;
}

// Appends every value, doubles in hex ("%a") so that equal text means equal bits.
void put(std::string& out, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%a,", v);
  out += buffer;
}
void put(std::string& out, long v) {
  out += std::to_string(v);
  out += ',';
}

// Every field of every evaluation.
std::string serialize(const std::vector<Evaluation>& evaluations) {
  std::string out;
  const auto summary = [&](const FitnessSummary& f) {
    for (double v : {f.fitness, f.n, f.s, f.d, f.c, f.T, f.ci_low, f.ci_high}) put(out, v);
    put(out, long{f.trials});
    put(out, long{f.choices});
  };
  for (const Evaluation& e : evaluations) {
    put(out, e.candidate.theta);
    put(out, e.candidate.rho);
    summary(e.overall);
    for (const FitnessSummary& f : e.per_variant) summary(f);
    for (const TrialRecord& t : e.trials) {
      put(out, long{t.chosen});
      for (double v : {t.start, t.duration, t.run_duration}) put(out, v);
      put(out, long{t.target});
      put(out, long{t.episodes});
      for (double c : t.final_counts) put(out, c);
      out += ';';
    }
    put(out, e.simulations);
    put(out, long{e.valid});
    out += e.error;
    out += '\n';
  }
  return out;
}

const std::vector<Candidate> kCandidates = {{1.0, 600.0}, {1.0, 10.0}, {0.1, 600.0}, {0.5, 1e6}};

TEST(Evaluator, OneAndTwoThreadsGiveIdenticalBytes) {
  std::string reference;
  for (int threads : {1, 2, 0, 1}) {
    Evaluator evaluator(fake_engine, small_protocol(), {.seed = 7, .threads = threads});
    const std::string bytes = serialize(evaluator.evaluate(kCandidates, 3));
    if (reference.empty()) reference = bytes;
    else EXPECT_EQ(bytes, reference) << "threads = " << threads;
  }
  EXPECT_GT(reference.size(), 1000u);
}

TEST(Evaluator, FakeEngineGivesPlausibleFitness) {
  // Sanity of the stand-in, so the other tests test something: strong positive feedback
  // (ρ = 600) makes choices, none at all (ρ = 0) makes fewer and shorter ones.
  Evaluator evaluator(fake_engine, small_protocol(), {.seed = 7, .threads = 2});
  const auto e = evaluator.evaluate(std::vector<Candidate>{{1.0, 600.0}, {1.0, 0.0}}, 0);
  EXPECT_GT(e[0].overall.n, 0.2);
  EXPECT_GT(e[0].overall.fitness, e[1].overall.fitness);
  EXPECT_TRUE(e[0].valid);
}

TEST(Evaluator, SummariesAreThePaperFitnessOfTheTrials) {
  Evaluator evaluator(fake_engine, small_protocol(), {.seed = 2, .threads = 2});
  const Evaluation e = evaluator.evaluate_one({1.0, 600.0}, 0);
  ASSERT_EQ(e.trials.size(), 10u);
  ASSERT_EQ(e.per_variant.size(), 2u);
  const std::span<const TrialRecord> all(e.trials);
  EXPECT_EQ(serialize({e}), serialize({e}));
  EXPECT_EQ(e.overall.fitness, paper_fitness(all).fitness);
  EXPECT_EQ(e.per_variant[0].fitness, paper_fitness(all.first(6)).fitness);
  EXPECT_EQ(e.per_variant[1].fitness, paper_fitness(all.last(4)).fitness);
  EXPECT_EQ(e.per_variant[0].trials, 6);
  EXPECT_EQ(e.per_variant[1].trials, 4);
  EXPECT_EQ(e.candidate.theta, 1.0);
  EXPECT_EQ(e.candidate.rho, 600.0);
}

// Records which (θ, ρ, variant by its second resource's radius) ran on which seed.
struct Recorder {
  std::mutex mutex;
  std::map<std::tuple<double, double, double>, std::vector<std::uint64_t>> seeds;
  sim::Engine engine() {
    return [this](const sim::Scenario& s, std::uint64_t seed) {
      {
        std::lock_guard lock(mutex);
        seeds[{s.controller.theta, s.controller.rho, s.resources[1].radius}].push_back(seed);
      }
      return fake_engine(s, seed);
    };
  }
  std::vector<std::uint64_t> sorted(double theta, double rho, double radius) {
    auto v = seeds.at({theta, rho, radius});
    std::sort(v.begin(), v.end());
    return v;
  }
};

TEST(Evaluator, CommonRandomNumbersGiveEveryCandidateTheSameTrialSeeds) {
  Recorder recorder;
  Evaluator evaluator(recorder.engine(), small_protocol(true), {.seed = 5, .threads = 2});
  evaluator.evaluate(std::vector<Candidate>{{1.0, 600.0}, {0.2, 3.0}}, 4);
  for (double radius : {0.3, 0.2}) {
    const auto a = recorder.sorted(1.0, 600.0, radius);
    EXPECT_EQ(a, recorder.sorted(0.2, 3.0, radius));
    EXPECT_EQ(a.size(), radius == 0.3 ? 6u : 4u);
  }
  // The seeds are the documented ones: (seed, purpose, round, variant, trial).
  std::vector<std::uint64_t> expected;
  for (int k = 0; k < 6; ++k) expected.push_back(trial_seed(5, sim::Stream::trial, 4, 0, k));
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(recorder.sorted(1.0, 600.0, 0.3), expected);
}

TEST(Evaluator, WithoutCommonRandomNumbersCandidatesGetTheirOwnSeeds) {
  Recorder recorder;
  Evaluator evaluator(recorder.engine(), small_protocol(false), {.seed = 5, .threads = 2});
  evaluator.evaluate(std::vector<Candidate>{{1.0, 600.0}, {0.2, 3.0}}, 4);
  const auto a = recorder.sorted(1.0, 600.0, 0.3), b = recorder.sorted(0.2, 3.0, 0.3);
  for (std::uint64_t seed : a) EXPECT_FALSE(std::binary_search(b.begin(), b.end(), seed));
}

TEST(Evaluator, RoundsAndPurposesDrawFreshTrials) {
  Recorder recorder;
  Evaluator evaluator(recorder.engine(), small_protocol(), {.seed = 5, .threads = 1});
  evaluator.evaluate_one({1.0, 600.0}, 0);
  const auto round0 = recorder.sorted(1.0, 600.0, 0.3);
  recorder.seeds.clear();
  evaluator.evaluate_one({1.0, 600.0}, 1);
  const auto round1 = recorder.sorted(1.0, 600.0, 0.3);
  recorder.seeds.clear();
  evaluator.evaluate_one({1.0, 600.0}, 0, sim::Stream::held_out);
  const auto held_out = recorder.sorted(1.0, 600.0, 0.3);
  for (std::uint64_t seed : round0) {
    EXPECT_FALSE(std::binary_search(round1.begin(), round1.end(), seed));
    EXPECT_FALSE(std::binary_search(held_out.begin(), held_out.end(), seed));
  }
  // And a different master seed, different trials.
  EXPECT_NE(trial_seed(5, sim::Stream::trial, 0, 0, 0), trial_seed(6, sim::Stream::trial, 0, 0, 0));
}

TEST(Evaluator, TwoGenotypesInOneGenerationStartFromTheSameRobotPositions) {
  // With the real simulator: record where the resources went and every robot's pose at t = 0.
  Protocol protocol = small_protocol();
  for (Variant& v : protocol.variants) {
    v.scenario.duration = 2.0;  // only the start matters here
    v.scenario.sample_period = 1.0;
    v.trials = 3;
  }
  std::mutex mutex;
  std::map<std::tuple<double, double, std::uint64_t>, std::string> starts;  // (θ, r1, seed)
  const sim::Engine engine = [&](const sim::Scenario& s, std::uint64_t seed) {
    std::vector<sim::PoseSample> poses;
    std::vector<sim::PlacedResource> placed;
    sim::RunOptions options;
    options.pose_period = 1.0;
    options.poses = &poses;
    options.placed = &placed;
    sim::OccupancyTrace trace = sim::simulate(s, seed, options);
    std::string start;
    for (const sim::PlacedResource& r : placed) {
      put(start, r.x);
      put(start, r.y);
    }
    for (const sim::PoseSample& p : poses)
      if (p.t == poses.front().t)
        for (double v : {p.x, p.y, p.heading}) put(start, v);
    std::lock_guard lock(mutex);
    starts[{s.controller.theta, s.resources[1].radius, seed}] = start;
    return trace;
  };
  Evaluator evaluator(engine, protocol, {.seed = 11, .threads = 2});
  const auto e = evaluator.evaluate(std::vector<Candidate>{{1.0, 600.0}, {0.1, 5.0}}, 9);
  ASSERT_TRUE(e[0].valid) << e[0].error;
  ASSERT_EQ(starts.size(), 12u);
  for (std::size_t v = 0; v < 2; ++v) {
    const double radius = protocol.variants[v].scenario.resources[1].radius;
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t seed = trial_seed(11, sim::Stream::trial, 9, v, k);
      const std::string& a = starts.at({1.0, radius, seed});
      EXPECT_FALSE(a.empty());
      EXPECT_EQ(a, starts.at({0.1, radius, seed})) << "variant " << v << " trial " << k;
    }
  }
}

TEST(Evaluator, EngineExceptionMarksOnlyThatEvaluationInvalid) {
  const sim::Engine engine = [](const sim::Scenario& s, std::uint64_t seed) {
    if (s.controller.theta == 0.3 && s.resources[1].radius == 0.2)
      throw std::runtime_error("robots could not be placed");
    return fake_engine(s, seed);
  };
  Evaluator evaluator(engine, small_protocol(), {.seed = 1, .threads = 2});
  const auto e = evaluator.evaluate(std::vector<Candidate>{{1.0, 600.0}, {0.3, 600.0}}, 0);
  EXPECT_TRUE(e[0].valid);
  EXPECT_TRUE(e[0].error.empty());
  EXPECT_FALSE(e[1].valid);
  EXPECT_EQ(e[1].overall.fitness, 0.0);
  EXPECT_EQ(e[1].per_variant[1].fitness, 0.0);
  EXPECT_NE(e[1].error.find("variant smaller trial 0"), std::string::npos) << e[1].error;
  EXPECT_NE(e[1].error.find("robots could not be placed"), std::string::npos) << e[1].error;
  EXPECT_EQ(e[1].simulations, 10);
}

TEST(Evaluator, NonFiniteCountMarksTheEvaluationInvalid) {
  const sim::Engine engine = [](const sim::Scenario& s, std::uint64_t seed) {
    sim::OccupancyTrace trace = fake_engine(s, seed);
    if (s.controller.rho == 1.0) trace.counts[7] = std::numeric_limits<double>::quiet_NaN();
    return trace;
  };
  Evaluator evaluator(engine, small_protocol(), {.seed = 1, .threads = 2});
  const auto e = evaluator.evaluate(std::vector<Candidate>{{1.0, 1.0}, {1.0, 600.0}}, 0);
  EXPECT_FALSE(e[0].valid);
  EXPECT_EQ(e[0].overall.fitness, 0.0);
  EXPECT_NE(e[0].error.find("variant larger trial 0"), std::string::npos) << e[0].error;
  EXPECT_NE(e[0].error.find("non-finite count"), std::string::npos) << e[0].error;
  EXPECT_TRUE(e[1].valid);
}

TEST(Evaluator, InfiniteCountOrTimeAnywhereMarksTheEvaluationInvalid) {
  const sim::Engine engine = [](const sim::Scenario& s, std::uint64_t seed) {
    sim::OccupancyTrace trace = fake_engine(s, seed);
    if (s.controller.rho == 2.0) trace.counts.back() = -std::numeric_limits<double>::infinity();
    if (s.controller.rho == 3.0) trace.counts[trace.counts.size() / 2] = 1e308 * 10.0;
    if (s.controller.rho == 4.0) trace.times[3] = std::numeric_limits<double>::quiet_NaN();
    if (s.controller.rho == 5.0) trace.counts.back() = std::numeric_limits<double>::max();
    return trace;
  };
  Evaluator evaluator(engine, small_protocol(), {.seed = 1, .threads = 2});
  const auto e = evaluator.evaluate(std::vector<Candidate>{{1.0, 2.0}, {1.0, 3.0}, {1.0, 4.0}, {1.0, 5.0}}, 0);
  EXPECT_FALSE(e[0].valid);
  EXPECT_NE(e[0].error.find("non-finite count -inf"), std::string::npos) << e[0].error;
  EXPECT_FALSE(e[1].valid);
  EXPECT_FALSE(e[2].valid);
  EXPECT_NE(e[2].error.find("non-finite time"), std::string::npos) << e[2].error;
  EXPECT_TRUE(e[3].valid) << "the largest finite double is finite";
}

TEST(Evaluator, MisshapenTraceMarksTheEvaluationInvalid) {
  const sim::Engine engine = [](const sim::Scenario& s, std::uint64_t seed) {
    sim::OccupancyTrace trace = fake_engine(s, seed);
    trace.counts.pop_back();
    return trace;
  };
  Evaluator evaluator(engine, small_protocol(), {.seed = 1, .threads = 1});
  const Evaluation e = evaluator.evaluate_one({1.0, 600.0}, 0);
  EXPECT_FALSE(e.valid);
  EXPECT_NE(e.error.find("counts"), std::string::npos) << e.error;
}

TEST(Evaluator, CountsSimulations) {
  Evaluator evaluator(fake_engine, small_protocol(), {.seed = 1, .threads = 2});
  EXPECT_EQ(evaluator.simulations_run(), 0);
  const auto e = evaluator.evaluate(kCandidates, 0);
  EXPECT_EQ(evaluator.simulations_run(), 40);
  EXPECT_EQ(e[0].simulations, 10);
  evaluator.evaluate_one({1.0, 1.0}, 1);
  EXPECT_EQ(evaluator.simulations_run(), 50);
  EXPECT_TRUE(evaluator.evaluate({}, 2).empty());
  EXPECT_EQ(evaluator.simulations_run(), 50);
}

TEST(Evaluator, CandidateParametersReachTheEngineAndNothingElseChanges) {
  const Protocol protocol = small_protocol();
  std::mutex mutex;
  std::vector<sim::Scenario> seen;
  const sim::Engine engine = [&](const sim::Scenario& s, std::uint64_t seed) {
    std::lock_guard lock(mutex);
    seen.push_back(s);
    return fake_engine(s, seed);
  };
  Evaluator evaluator(engine, protocol, {.seed = 1, .threads = 2});
  evaluator.evaluate_one({0.25, 42.0}, 0);
  ASSERT_EQ(seen.size(), 10u);
  for (const sim::Scenario& s : seen) {
    EXPECT_EQ(s.controller.theta, 0.25);
    EXPECT_EQ(s.controller.rho, 42.0);
    EXPECT_EQ(s.robots, 6);
    EXPECT_EQ(s.controller.decision_period, protocol.variants[0].scenario.controller.decision_period);
  }
  EXPECT_EQ(evaluator.protocol().variants[0].scenario.controller.rho, 600.0);  // untouched
}

// The robot engine's shared form (sim::simulate_shared) runs one trial for every candidate at
// once. It must not change a single byte of any evaluation: compared against the same simulator
// offered without it (one run per job), at 1 and 2 threads, with duplicates, a candidate with a
// further setting (which cannot share), and common random numbers on and off.
TEST(Evaluator, TheSharedFormGivesTheSameBytesAsOneRunPerJob) {
  const sim::Engine plain = [](const sim::Scenario& s, std::uint64_t seed) { return sim::simulate(s, seed); };
  std::vector<Candidate> candidates = {{1.0, 600.0}, {1.0, 10.0}, {0.1, 600.0}, {0.5, 1e6},
                                       {1.0, 600.0}, {0.0, 0.0},  {0.9, 3.0},   {0.3, 1e9}};
  candidates.push_back({0.4, 1e4, {{"mean_run_duration", 3.0}}});
  for (bool crn : {true, false}) {
    Evaluator reference(plain, test::small_protocol(crn, 4, 3), {.seed = 11, .threads = 1});
    const std::string expected = serialize(reference.evaluate(candidates, 2));
    for (int threads : {1, 2}) {
      Evaluator shared(sim::robot_engine(), test::small_protocol(crn, 4, 3), {.seed = 11, .threads = threads});
      EXPECT_EQ(serialize(shared.evaluate(candidates, 2)), expected) << "crn " << crn << ", threads " << threads;
    }
  }
}

// One call of the shared form per trial under common random numbers, none without them; and a
// candidate the engine refuses (θ > 1) fails alone, with the message one run per job gives.
TEST(Evaluator, TheSharedFormRunsOncePerTrialAndFallsBackWhenItRefuses) {
  std::atomic<int> runs = 0, shared_runs = 0;
  const sim::Engine counting(
      [&](const sim::Scenario& s, std::uint64_t seed) {
        ++runs;
        return sim::simulate(s, seed);
      },
      [&](const sim::Scenario& s, std::uint64_t seed, std::span<const sim::LeaveRule> rules) {
        ++shared_runs;
        return sim::simulate_shared(s, seed, rules);
      });
  const std::vector<Candidate> four = {{1.0, 600.0}, {0.2, 10.0}, {0.7, 1e5}, {0.05, 1e7}};
  Evaluator crn(counting, test::small_protocol(true, 4, 3), {.seed = 3, .threads = 2});
  crn.evaluate(four, 0);
  EXPECT_EQ(shared_runs.load(), 7);
  EXPECT_EQ(runs.load(), 0);
  Evaluator own(counting, test::small_protocol(false, 4, 3), {.seed = 3, .threads = 2});
  own.evaluate(four, 0);
  EXPECT_EQ(shared_runs.load(), 7);
  EXPECT_EQ(runs.load(), 28);

  const sim::Engine plain = [](const sim::Scenario& s, std::uint64_t seed) { return sim::simulate(s, seed); };
  const std::vector<Candidate> with_bad = {{1.0, 600.0}, {1.5, 600.0}, {0.2, 10.0}};
  Evaluator reference(plain, test::small_protocol(true, 4, 3), {.seed = 3, .threads = 1});
  Evaluator shared(sim::robot_engine(), test::small_protocol(true, 4, 3), {.seed = 3, .threads = 2});
  const std::vector<Evaluation> got = shared.evaluate(with_bad, 1);
  EXPECT_EQ(serialize(got), serialize(reference.evaluate(with_bad, 1)));
  EXPECT_TRUE(got[0].valid);
  EXPECT_FALSE(got[1].valid);
  EXPECT_NE(got[1].error.find("theta"), std::string::npos) << got[1].error;
  EXPECT_TRUE(got[2].valid);
}

TEST(Evaluator, RejectsBadOptionsAndProtocolNamingTheField) {
  try {
    Evaluator evaluator(fake_engine, small_protocol(), {.seed = 1, .threads = -1});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("threads = -1"), std::string::npos) << e.what();
  }
  Protocol bad = small_protocol();
  bad.variants[0].trials = 0;
  try {
    Evaluator evaluator(fake_engine, bad, {});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("trials = 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace swarmtune::fitness
