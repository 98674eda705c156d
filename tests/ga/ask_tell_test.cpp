// ga::AskTell (ga/ask_tell.h): any optimiser driven one point at a time from outside gives the
// points and the log run(objective, request) gives with that objective, for the GA (a batch per
// generation), NLopt and pagmo2 (a point at a time); it says when the optimiser waits for values,
// refuses a ticket it did not hand out, ends when the budget is spent, and stops its thread when
// destroyed mid-batch.

#include "ga/ask_tell.h"

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ga/config.h"
#include "ga/optimiser.h"
#include "ga/space.h"

namespace swarmtune::ga {
namespace {

GaConfig two_reals(int population = 8) {
  GaConfig c;
  c.program_names = true;
  c.population = population;
  c.reevaluate_top = 2;
  c.hall_of_fame = 1;
  for (const char* name : {"x", "y"}) {
    Parameter p;
    p.name = name;
    p.lo = -2.0;
    p.hi = 2.0;
    p.sigma = 0.4;
    c.declared.push_back(p);
  }
  return c;
}

double bowl(const fitness::Candidate& c) {
  return -(std::pow(c.extra[0].value - 0.5, 2) + std::pow(c.extra[1].value + 0.25, 2));
}

fitness::Evaluation evaluation(const fitness::Candidate& c) {
  fitness::Evaluation e;
  e.candidate = c;
  e.overall.fitness = bowl(c);
  e.simulations = 1;
  return e;
}

const Objective kBowl = [](std::span<const fitness::Candidate> candidates, std::uint64_t) {
  std::vector<fitness::Evaluation> out;
  for (const fitness::Candidate& c : candidates) out.push_back(evaluation(c));
  return out;
};

OptimiseRequest request(long budget) {
  OptimiseRequest r;
  r.budget = budget;
  r.seed = 11;
  return r;
}

std::vector<double> fitnesses(const std::vector<LogEntry>& log) {
  std::vector<double> out;
  for (const LogEntry& e : log) out.push_back(e.fitness);
  return out;
}

TEST(AskTell, GivesThePointsAndLogRunGivesForEveryFamily) {
  for (const char* name : {"ga", "LN_SBPLX", "cmaes", "ga+LN_BOBYQA"}) {
    OptimiserOptions options;
    options.ga = two_reals();
    const Optimiser optimiser = make_optimiser(name, options);
    const OptimiserRun direct = optimiser.run(kBowl, request(90));
    AskTell driven(optimiser, request(90));
    std::vector<double> told;
    while (const auto asked = driven.ask()) {
      told.push_back(bowl(asked->candidate));
      driven.tell(asked->ticket, evaluation(asked->candidate));
    }
    EXPECT_EQ(told, fitnesses(direct.log)) << name;
    ASSERT_NE(driven.run(), nullptr) << name;
    EXPECT_EQ(fitnesses(driven.run()->log), fitnesses(direct.log)) << name;
    EXPECT_EQ(driven.run()->stops, direct.stops) << name;
    EXPECT_FALSE(driven.ask().has_value()) << name;  // over, and stays over
  }
}

TEST(AskTell, AGenerationIsAskedWholeAndToldInAnyOrder) {
  OptimiserOptions options;
  options.ga = two_reals(6);
  AskTell driven(make_optimiser("ga", options), request(1000));
  std::vector<AskTell::Asked> generation;
  for (int i = 0; i < 6; ++i) generation.push_back(*driven.ask());
  EXPECT_EQ(driven.outstanding(), (std::vector<std::size_t>{0, 1, 2, 3, 4, 5}));
  try {
    driven.ask();
    FAIL() << "asked beyond a generation not told";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("waits for the values of the 6 point(s) asked and not yet told"));
  }
  for (auto it = generation.rbegin(); it != generation.rend(); ++it) driven.tell(it->ticket, evaluation(it->candidate));
  EXPECT_TRUE(driven.outstanding().empty());
  const auto next = driven.ask();
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->ticket, 6u);
  EXPECT_EQ(next->round, 1u);  // generation 1
}

TEST(AskTell, RefusesATicketNotAskedOrToldTwice) {
  OptimiserOptions options;
  options.ga = two_reals();
  AskTell driven(make_optimiser("LN_SBPLX", options), request(100));
  const auto first = driven.ask();
  ASSERT_TRUE(first.has_value());
  EXPECT_THROW(driven.tell(first->ticket + 1, evaluation(first->candidate)), std::invalid_argument);
  driven.tell(first->ticket, evaluation(first->candidate));
  EXPECT_THROW(driven.tell(first->ticket, evaluation(first->candidate)), std::invalid_argument);
}

TEST(AskTell, DestroyedMidBatchStopsItsThread) {
  for (const char* name : {"ga", "LN_SBPLX", "xnes", "ga+LN_SBPLX"}) {
    OptimiserOptions options;
    options.ga = two_reals();
    auto driven = std::make_unique<AskTell>(make_optimiser(name, options), request(1000));
    ASSERT_TRUE(driven->ask().has_value());
    driven.reset();  // returns: the waiting objective is woken and the run unwound
  }
}

TEST(AskTell, RethrowsWhatTheOptimiserThrows) {
  OptimiserOptions options;
  options.ga = two_reals();
  AskTell driven(make_optimiser("ga", options), request(1000));
  // Every evaluation invalid: the ledger stops the run once ten are (kFailFastEvaluations), after
  // generation 1's batch.
  try {
    for (int i = 0; i < 100; ++i) {
      const auto asked = driven.ask();
      fitness::Evaluation e = evaluation(asked->candidate);
      e.valid = false;
      e.error = "broken";
      driven.tell(asked->ticket, e);
    }
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("broken"));
  }
}

}  // namespace
}  // namespace swarmtune::ga
