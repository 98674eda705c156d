#pragma once
// Random streams. Every stream is derived from (master seed, purpose, indices) by a hash, never
// from a shared generator, so a simulation's numbers do not depend on which thread ran it.
// Raw 64-bit output is mapped to numbers here, not through <random>'s distributions, whose
// algorithms differ between standard libraries.

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <numbers>

namespace swarmtune::sim {

// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Seed for the stream identified by (master, purpose, indices...). Order matters.
constexpr std::uint64_t derive_seed(std::uint64_t master, std::initializer_list<std::uint64_t> path) {
  std::uint64_t h = mix64(master ^ 0x5357524d54554e45ULL);  // "SWRMTUNE"
  for (std::uint64_t part : path) h = mix64(h ^ mix64(part));
  return h;
}

// Named purposes for derive_seed, so two uses of one seed never share a stream.
enum class Stream : std::uint64_t {
  trial = 1,      // a simulation: (seed, generation, trial)
  placement = 2,  // resource and robot placement inside one simulation
  robot = 3,      // a robot's own behaviour stream
  ga = 4,         // GA breeding: (seed, generation)
  held_out = 5,   // held-out re-evaluation trials
  optimiser = 6,  // an optimiser's own stream (NLopt seeds, restarts)
  model = 7,      // mean-field / stochastic model runs
};

constexpr std::uint64_t stream_id(Stream s) { return static_cast<std::uint64_t>(s); }

// xoshiro256** (Blackman & Vigna): fast, 256-bit state, seeded through SplitMix64.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t z = seed;
    for (auto& word : s_) {
      z += 0x9e3779b97f4a7c15ULL;
      word = mix64(z);
    }
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift, bias below 2^-32 for small n).
  std::uint64_t below(std::uint64_t n) {
    __extension__ using u128 = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<u128>(next()) * n) >> 64);
  }
  bool bernoulli(double p) { return uniform() < p; }
  // Exponential with the given mean.
  double exponential(double mean) { return -mean * std::log1p(-uniform()); }
  // Standard normal by the Marsaglia polar method (deterministic given the stream).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace swarmtune::sim
