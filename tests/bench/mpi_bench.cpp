// The MPI backend's cost (fitness/cluster.h): one paper generation (64 genotypes × 100 trials =
// 6400 simulations) on a stand-in engine, in one process or spread over an MPI job. Run it both
// ways and compare:
//   ./build/tests/bench/mpi_bench                         TBB alone (the distributor unused)
//   mpirun -np 2 ./build/tests/bench/mpi_bench            rank 0 + 1 worker, each on --threads
// work:0 is an engine that only builds a full-length trace (≈ 10 µs), so the difference per
// simulation between the two runs is the MPI path's overhead per job; work:1 adds ≈ 1 ms of busy
// work per simulation, so that 1 rank × 2 threads and 2 ranks × 1 thread can be compared on a
// generation of real size. bytes_per_sim counts every byte rank 0 sent and received.

#include <cstdint>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "fitness/cluster.h"
#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "sim/rng.h"
#include "tests/support/traces.h"

namespace {

using namespace swarmtune;

constexpr std::uint64_t kWorkSteps = 1'200'000;  // xoshiro steps: ≈ 1 ms
constexpr int kGenotypes = 64;

fitness::Cluster* g_cluster = nullptr;  // this program's MPI job, set in main

// The group gathers on the target at 1000 s: a choice for detect_choice to find.
sim::OccupancyTrace gathering(const sim::Scenario& s, std::uint64_t seed, std::uint64_t steps) {
  sim::Rng rng(seed);
  std::uint64_t acc = 0;
  for (std::uint64_t k = 0; k < steps; ++k) acc ^= rng.next() + (acc << 1);
  benchmark::DoNotOptimize(acc);
  sim::OccupancyTrace trace = swarmtune::test::trace_header(s);
  const auto samples = static_cast<std::size_t>(s.duration / s.sample_period);
  for (std::size_t k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) * s.sample_period;
    const double on = t >= 1000.0 ? s.robots : 0.0;
    trace.times.push_back(t);
    trace.counts.push_back(s.robots - on);
    for (int r = 0; r < trace.resources; ++r) trace.counts.push_back(r == trace.target ? on : 0.0);
  }
  return trace;
}

sim::Engine engine_named(const std::string& name) {
  const std::uint64_t steps = name == "work1" ? kWorkSteps : 0;
  return [steps](const sim::Scenario& s, std::uint64_t seed) { return gathering(s, seed, steps); };
}

void BM_Generation(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  const std::string engine = state.range(1) != 0 ? "work1" : "work0";
  fitness::EvaluatorOptions options{
      .seed = 1, .threads = threads, .engine = engine, .distributor = g_cluster->distributor()};
  fitness::Evaluator evaluator(engine_named(engine), fitness::paper_protocol(), options);
  std::vector<fitness::Candidate> pool;
  for (int c = 0; c < kGenotypes; ++c) pool.push_back({1.0 - 0.01 * c, 600.0 + c});
  const fitness::Cluster::Traffic before = g_cluster->traffic();
  std::uint64_t round = 0;
  for (auto _ : state) {
    const auto evaluations = evaluator.evaluate(pool, round++);
    benchmark::DoNotOptimize(evaluations.data());
  }
  const fitness::Cluster::Traffic after = g_cluster->traffic();
  const auto sims = static_cast<double>(evaluator.simulations_run());
  state.SetItemsProcessed(evaluator.simulations_run());
  state.counters["ranks"] = g_cluster->size();
  state.counters["us_per_sim"] =
      benchmark::Counter(sims * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["bytes_per_sim"] =
      static_cast<double>(after.bytes_sent - before.bytes_sent + after.bytes_received - before.bytes_received) / sims;
  state.counters["remote_share"] = static_cast<double>(after.jobs_remote - before.jobs_remote) / sims;
  state.counters["msgs_per_gen"] =
      static_cast<double>(after.messages - before.messages) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Generation)
    ->ArgNames({"threads", "work"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK(BM_Generation)
    ->ArgNames({"threads", "work"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);
// A fixed amount of work (20 generations, 128 000 jobs) for CPU-time accounting of whole
// processes (user + sys of every rank, which does not depend on the machine's load as wall time
// does): results/PERFORMANCE.md.
BENCHMARK(BM_Generation)
    ->ArgNames({"threads", "work"})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(20);

}  // namespace

int main(int argc, char** argv) {
  fitness::Cluster cluster(argc, argv);
  if (cluster.is_worker()) return cluster.serve(engine_named);
  g_cluster = &cluster;
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
