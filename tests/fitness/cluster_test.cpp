// The MPI backend at the library level (fitness/cluster.h), run by ctest as
// `mpirun -np 3 cluster_tests`: rank 0 runs these tests, ranks 1 and 2 serve. Every evaluation
// through the distributor is compared with the same evaluator's in-process evaluation, field by
// field and bit for bit; a worker that cannot build what it is sent makes evaluate() throw its
// message on rank 0, and the job carries on.

#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/protocols.h"
#include "tests/support/traces.h"

#include "fitness/cluster.h"
#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "sim/rng.h"

namespace swarmtune::fitness {
namespace {

Cluster* g_cluster = nullptr;  // this program's MPI job (main)

Protocol small_protocol(bool common_random_numbers) { return test::small_protocol(common_random_numbers, 7, 5); }

// A deterministic stand-in for the simulator: the group gathers on a resource drawn from the
// seed, at a time that depends on θ, ρ and the seed; θ = 0.5 throws (a failing simulation).
sim::OccupancyTrace gathering(const sim::Scenario& s, std::uint64_t seed) {
  if (s.controller.theta == 0.5) throw std::runtime_error("θ = 0.5 is cursed");
  sim::Rng rng(seed ^ std::hash<double>{}(s.controller.theta) ^ std::hash<double>{}(s.controller.rho));
  sim::OccupancyTrace trace = swarmtune::test::trace_header(s);
  const int chosen = static_cast<int>(rng.below(s.resources.size()));
  const double at = rng.uniform(0.0, s.duration);
  for (double t = 0.0; t < s.duration; t += s.sample_period) {
    const double on = t >= at ? s.robots : 0.0;
    trace.times.push_back(t);
    trace.counts.push_back(s.robots - on);
    for (int r = 0; r < trace.resources; ++r) trace.counts.push_back(r == chosen ? on : 0.0);
  }
  return trace;
}

sim::Engine engine_named(const std::string& name) {
  if (name != "gathering") throw std::invalid_argument("unknown engine \"" + name + "\"");
  return gathering;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same(const FitnessSummary& a, const FitnessSummary& b) {
  for (auto field : {&FitnessSummary::fitness, &FitnessSummary::n, &FitnessSummary::s, &FitnessSummary::d,
                     &FitnessSummary::c, &FitnessSummary::T, &FitnessSummary::ci_low, &FitnessSummary::ci_high})
    EXPECT_TRUE(same_bits(a.*field, b.*field)) << a.*field << " vs " << b.*field;
  EXPECT_EQ(a.trials, b.trials);
  EXPECT_EQ(a.choices, b.choices);
}

void expect_same(const std::vector<Evaluation>& a, const std::vector<Evaluation>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    expect_same(a[k].overall, b[k].overall);
    ASSERT_EQ(a[k].per_variant.size(), b[k].per_variant.size());
    for (std::size_t v = 0; v < a[k].per_variant.size(); ++v) expect_same(a[k].per_variant[v], b[k].per_variant[v]);
    EXPECT_EQ(a[k].valid, b[k].valid);
    EXPECT_EQ(a[k].error, b[k].error);
    EXPECT_EQ(a[k].simulations, b[k].simulations);
    ASSERT_EQ(a[k].trials.size(), b[k].trials.size());
    for (std::size_t t = 0; t < a[k].trials.size(); ++t) {
      EXPECT_EQ(a[k].trials[t].chosen, b[k].trials[t].chosen);
      EXPECT_TRUE(same_bits(a[k].trials[t].start, b[k].trials[t].start));
      EXPECT_EQ(a[k].trials[t].final_counts, b[k].trials[t].final_counts);
    }
  }
}

std::vector<Candidate> pool(int n) {
  std::vector<Candidate> out;
  for (int c = 0; c < n; ++c) out.push_back({0.9 - 0.013 * c, 100.0 * (c + 1)});
  return out;
}

class ClusterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!g_cluster || !g_cluster->distributor()) GTEST_SKIP() << "run under mpirun -np 3";
  }
  EvaluatorOptions options(int threads, std::string engine = "gathering") const {
    return {.seed = 42, .threads = threads, .engine = std::move(engine), .distributor = g_cluster->distributor()};
  }
};

TEST_F(ClusterTest, EvaluationsAreTheInProcessOnesBitForBit) {
  for (bool crn : {true, false}) {
    for (int threads : {1, 2}) {
      Evaluator spread(gathering, small_protocol(crn), options(threads));
      Evaluator local(gathering, small_protocol(crn), {.seed = 42, .threads = 1});
      for (std::uint64_t round : {0u, 3u}) {
        const auto candidates = pool(23);
        expect_same(spread.evaluate(candidates, round, sim::Stream::held_out),
                    local.evaluate(candidates, round, sim::Stream::held_out));
      }
      EXPECT_EQ(spread.simulations_run(), local.simulations_run());
    }
  }
  // Most of the jobs ran on the workers, not all on rank 0.
  const Cluster::Traffic t = g_cluster->traffic();
  EXPECT_GT(t.jobs_remote, 0u);
  EXPECT_GT(t.bytes_received, t.jobs_remote * 40);
}

TEST_F(ClusterTest, AFailingSimulationIsTheSameInvalidEvaluationAsInProcess) {
  Evaluator spread(gathering, small_protocol(true), options(1));
  Evaluator local(gathering, small_protocol(true), {.seed = 42, .threads = 1});
  std::vector<Candidate> candidates = pool(9);
  candidates[5].theta = 0.5;
  const auto a = spread.evaluate(candidates, 1);
  expect_same(a, local.evaluate(candidates, 1));
  EXPECT_FALSE(a[5].valid);
  EXPECT_NE(a[5].error.find("variant larger trial 0"), std::string::npos) << a[5].error;
  EXPECT_NE(a[5].error.find("θ = 0.5 is cursed"), std::string::npos) << a[5].error;
  EXPECT_TRUE(a[4].valid);
}

TEST_F(ClusterTest, AWorkerThatCannotBuildTheEngineFailsTheBatchWithItsMessage) {
  // Rank 0 has the engine; the workers are sent a name they do not know.
  Evaluator broken(gathering, small_protocol(true), options(1, "no-such-engine"));
  try {
    broken.evaluate(pool(30), 0);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("MPI rank "), std::string::npos) << what;
    EXPECT_NE(what.find("unknown engine \"no-such-engine\""), std::string::npos) << what;
  }
  // The job goes on: the next batch runs and matches.
  Evaluator spread(gathering, small_protocol(true), options(1));
  Evaluator local(gathering, small_protocol(true), {.seed = 42, .threads = 1});
  expect_same(spread.evaluate(pool(12), 2), local.evaluate(pool(12), 2));
}

TEST_F(ClusterTest, ConcurrentEvaluatorsTakeTurnsAndEachGetsItsOwnResults) {
  // As compare does: several threads, each with its own evaluator (other seeds, protocols).
  std::vector<std::vector<Evaluation>> spread(4), local(4);
  {
    std::vector<std::jthread> threads;
    for (int k = 0; k < 4; ++k)
      threads.emplace_back([&, k] {
        EvaluatorOptions o = options(1);
        o.seed = 100 + static_cast<std::uint64_t>(k);
        Evaluator e(gathering, small_protocol(k % 2 == 0), o);
        for (std::uint64_t round = 0; round < 3; ++round) {
          auto r = e.evaluate(pool(5 + k), round);
          spread[static_cast<std::size_t>(k)].insert(spread[static_cast<std::size_t>(k)].end(), r.begin(), r.end());
        }
      });
  }
  for (int k = 0; k < 4; ++k) {
    Evaluator e(gathering, small_protocol(k % 2 == 0), {.seed = 100 + static_cast<std::uint64_t>(k), .threads = 1});
    for (std::uint64_t round = 0; round < 3; ++round) {
      auto r = e.evaluate(pool(5 + k), round);
      local[static_cast<std::size_t>(k)].insert(local[static_cast<std::size_t>(k)].end(), r.begin(), r.end());
    }
    expect_same(spread[static_cast<std::size_t>(k)], local[static_cast<std::size_t>(k)]);
  }
}

}  // namespace
}  // namespace swarmtune::fitness

int main(int argc, char** argv) {
  swarmtune::fitness::Cluster cluster(argc, argv);
  if (cluster.is_worker()) return cluster.serve(swarmtune::fitness::engine_named);
  swarmtune::fitness::g_cluster = &cluster;
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
