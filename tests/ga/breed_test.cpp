#include "ga/breed.h"
#include "ga/space.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "ga/generational.h"

namespace swarmtune::ga {
namespace {

// |count − N p| within 4 binomial standard deviations: a correct implementation fails this
// with probability about 6e-5 per check, and the seeds are fixed, so it never flakes.
void expect_binomial(long count, long draws, double p, const char* what) {
  const double mean = static_cast<double>(draws) * p;
  const double sd = std::sqrt(static_cast<double>(draws) * p * (1.0 - p));
  EXPECT_LE(std::abs(static_cast<double>(count) - mean), 4.0 * sd)
      << what << ": " << count << " of " << draws << ", expected " << mean << " ± 4×" << sd;
}

std::vector<double> random_fitness(std::size_t n, sim::Rng& rng) {
  std::vector<double> f(n);
  for (double& x : f) x = rng.uniform();
  return f;
}

TEST(Counts, PaperFractionsRoundToThreeClonesAndFortyFiveParents) {
  const GaConfig config;
  EXPECT_EQ(elite_count(config), 3);    // 0.05 × 64 = 3.2
  EXPECT_EQ(parent_count(config), 45);  // 0.70 × 64 = 44.8
  GaConfig halves;
  halves.population = 10;
  halves.elite_fraction = 0.25;  // 2.5 → 3, halves round up
  EXPECT_EQ(elite_count(halves), 3);
}

TEST(Rank, OrdersBestFirstWithInvalidLastAndTiesByIndex) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> f = {0.2, nan, 0.9, 0.2, -std::numeric_limits<double>::infinity(), 0.5};
  const std::vector<std::size_t> expected = {2, 5, 0, 3, 1, 4};
  EXPECT_EQ(rank_by_fitness(f), expected);
}

TEST(Breed, ClonesSurviveUnchangedInRankOrder) {
  const GaConfig config;
  sim::Rng rng(7);
  for (int round = 0; round < 50; ++round) {
    const std::vector<Genotype> current = initial_population(config, rng);
    const std::vector<double> f = random_fitness(current.size(), rng);
    const std::vector<std::size_t> ranked = rank_by_fitness(f);
    const std::vector<Genotype> next = breed(config, current, ranked, rng);
    ASSERT_EQ(next.size(), 64u);
    for (int i = 0; i < elite_count(config); ++i) {
      const auto k = static_cast<std::size_t>(i);
      EXPECT_EQ(std::bit_cast<std::uint64_t>(next[k].genes[0]),
                std::bit_cast<std::uint64_t>(current[ranked[k]].genes[0]));
      EXPECT_EQ(std::bit_cast<std::uint64_t>(next[k].genes[1]),
                std::bit_cast<std::uint64_t>(current[ranked[k]].genes[1]));
    }
  }
}

TEST(Breed, ParentsComeOnlyFromTheBestSeventyPercentUniformly) {
  const GaConfig config;
  sim::Rng rng(11);
  std::vector<long> by_rank(64, 0);
  long children = 0;
  for (int round = 0; round < 2000; ++round) {
    const std::vector<Genotype> current = initial_population(config, rng);
    const std::vector<std::size_t> ranked = rank_by_fitness(random_fitness(current.size(), rng));
    std::vector<std::size_t> rank_of(64);
    for (std::size_t r = 0; r < ranked.size(); ++r) rank_of[ranked[r]] = r;
    std::vector<std::size_t> parents;
    breed(config, current, ranked, rng, &parents);
    for (std::size_t i = static_cast<std::size_t>(elite_count(config)); i < parents.size(); ++i) {
      ++by_rank[rank_of[parents[i]]];
      ++children;
    }
  }
  for (std::size_t r = 45; r < 64; ++r) EXPECT_EQ(by_rank[r], 0) << "rank " << r << " bred";
  for (std::size_t r = 0; r < 45; ++r) expect_binomial(by_rank[r], children, 1.0 / 45, "parent rank");
}

TEST(Vary, MutationAndReinitialisationRatesWithinFourSigma) {
  const GaConfig config;  // 0.2 and 0.07 per gene
  sim::Rng rng(3);
  long mutated[2] = {0, 0}, reinit[2] = {0, 0};
  const long draws = 200'000;
  for (long i = 0; i < draws; ++i) {
    GeneOp ops[2];
    vary(config, Genotype{{0.5, 4.5}}, rng, ops);
    for (int gene = 0; gene < 2; ++gene) {
      mutated[gene] += ops[gene] == GeneOp::mutated;
      reinit[gene] += ops[gene] == GeneOp::reinitialised;
    }
  }
  for (int gene = 0; gene < 2; ++gene) {
    expect_binomial(mutated[gene], draws, 0.2, gene == 0 ? "theta mutated" : "rho mutated");
    expect_binomial(reinit[gene], draws, 0.07, gene == 0 ? "theta reinit" : "rho reinit");
  }
}

TEST(Vary, MutationStepHasTheConfiguredSigma) {
  GaConfig config;
  config.mutation_probability = 1.0;
  config.reinit_probability = 0.0;
  sim::Rng rng(5);
  double sum_t = 0, sq_t = 0, sum_g = 0, sq_g = 0;
  const int draws = 100'000;
  for (int i = 0; i < draws; ++i) {
    // Mid-range start: clipping at 5σ (θ) and 4σ (g) away changes the moments negligibly.
    const Genotype g = vary(config, Genotype{{0.5, 4.5}}, rng);
    sum_t += g.genes[0] - 0.5, sq_t += (g.genes[0] - 0.5) * (g.genes[0] - 0.5);
    sum_g += g.genes[1] - 4.5, sq_g += (g.genes[1] - 4.5) * (g.genes[1] - 4.5);
  }
  // Standard error of a sample σ is σ/√(2N) ≈ 0.22% here; allow 2%.
  EXPECT_NEAR(std::sqrt(sq_t / draws - (sum_t / draws) * (sum_t / draws)), 0.1, 0.002);
  EXPECT_NEAR(std::sqrt(sq_g / draws - (sum_g / draws) * (sum_g / draws)), 1.1, 0.025);
}

TEST(Vary, GenesStayWithinBoundsUnderLargeSteps) {
  GaConfig config;
  config.sigma_theta = 5.0;
  config.sigma_rho_gene = 50.0;
  config.mutation_probability = 0.6;
  config.reinit_probability = 0.4;
  sim::Rng rng(9);
  std::vector<Genotype> population = initial_population(config, rng);
  for (int generation = 0; generation < 300; ++generation) {
    const std::vector<std::size_t> ranked = rank_by_fitness(random_fitness(population.size(), rng));
    population = breed(config, population, ranked, rng);
    for (const Genotype& g : population) ASSERT_TRUE(within(g, config)) << g.genes[0] << ", " << g.genes[1];
  }
}

TEST(Vary, ReinitialisationIsUniformOverTheBounds) {
  GaConfig config;
  config.mutation_probability = 0.0;
  config.reinit_probability = 1.0;
  sim::Rng rng(13);
  std::vector<long> bins(9, 0);  // decades of ρ
  const long draws = 90'000;
  for (long i = 0; i < draws; ++i) {
    const Genotype g = vary(config, Genotype{{0.5, 4.5}}, rng);
    ++bins[std::min<std::size_t>(8, static_cast<std::size_t>(g.genes[1]))];
  }
  for (long count : bins) expect_binomial(count, draws, 1.0 / 9, "decade of rho");
}

TEST(Genotype, LogEncodingDecodesToPowersOfTen) {
  const GaConfig log_space;
  GaConfig linear_space;
  linear_space.rho_encoding = RhoEncoding::linear;
  linear_space.bounds.rho_gene_max = 1e9;
  const fitness::Candidate c = decode(Genotype{{0.75, std::log10(600.0)}}, log_space);
  EXPECT_DOUBLE_EQ(c.theta, 0.75);
  EXPECT_NEAR(c.rho, 600.0, 1e-9);
  EXPECT_DOUBLE_EQ(decode(Genotype{{0.5, 600.0}}, linear_space).rho, 600.0);
  EXPECT_NEAR(encode({1.0, 1e6}, log_space).genes[1], 6.0, 1e-12);
}

TEST(Generational, SameSeedBreedsTheSamePopulations) {
  const GaConfig config;
  GaState a = start(config, 42), b = start(config, 42);
  sim::Rng rng(1);
  for (int g = 0; g < 5; ++g) {
    std::vector<fitness::Evaluation> e(a.population.size());
    for (auto& x : e) x.overall.fitness = rng.uniform();
    tell(config, 42, a, summarise(a, e));
    tell(config, 42, b, summarise(b, e));
    ASSERT_EQ(a.population, b.population);
  }
  EXPECT_NE(start(config, 42).population, start(config, 43).population);
}

}  // namespace
}  // namespace swarmtune::ga
