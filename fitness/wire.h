#pragma once
// The bytes the MPI backend sends between ranks (fitness/cluster.h): what a rank needs to run
// jobs of a batch, and the results it sends back. Numbers travel as their raw bytes (every rank
// of one job runs the same binary on the same kind of machine), so a result decoded on rank 0 is
// bit for bit the one computed on the worker. A decoder that runs out of bytes or meets a bad
// length throws std::runtime_error instead of reading past the end.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fitness/evaluator.h"

namespace swarmtune::fitness::wire {

using Bytes = std::vector<std::byte>;

// Once per (worker, evaluator): how to rebuild the engine and the protocol.
struct Context {
  std::string engine;
  std::string protocol_toml;
  int threads = 0;
};
// Once per (worker, batch): the candidates and the batch's stream.
struct Batch {
  std::uint64_t id = 0;
  std::uint64_t seed = 0, round = 0;
  std::uint64_t purpose = 0;  // sim::stream_id
  std::vector<Candidate> candidates;
};
// A chunk of jobs [first, first + count) of batch `batch`.
struct Work {
  std::uint64_t batch = 0;
  std::uint64_t first = 0, count = 0;
};
// The results of one Work, in job order.
struct Results {
  std::uint64_t batch = 0;
  std::uint64_t first = 0;
  std::vector<JobResult> jobs;
};

Bytes encode(const Context& context);
Bytes encode(const Batch& batch);
Bytes encode(const Work& work);
Bytes encode(const Results& results);
Bytes encode_text(const std::string& text);  // a worker's failure message

Context decode_context(std::span<const std::byte> bytes);
Batch decode_batch(std::span<const std::byte> bytes);
Work decode_work(std::span<const std::byte> bytes);
Results decode_results(std::span<const std::byte> bytes);
std::string decode_text(std::span<const std::byte> bytes);

}  // namespace swarmtune::fitness::wire
