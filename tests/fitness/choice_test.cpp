#include "fitness/choice.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace swarmtune::fitness {
namespace {

// A trace of N = 10 robots on two resources (r0 the target), one sample per second from t = 0
// to t = T − 1, built from (first sample, last sample, robots on r0, robots on r1) segments; the
// robots not on a resource are outside.
struct Segment {
  int from, to;  // sample indices, inclusive
  double r0, r1;
};

sim::OccupancyTrace make_trace(int samples, const std::vector<Segment>& segments,
                               std::vector<double> appears_at = {0.0, 0.0}) {
  sim::OccupancyTrace trace;
  trace.robots = 10;
  trace.resources = 2;
  trace.target = 0;
  trace.duration = samples;  // s
  trace.appears_at = std::move(appears_at);
  for (int k = 0; k < samples; ++k) {
    trace.times.push_back(k);
    double r0 = 0, r1 = 0;
    for (const Segment& s : segments)
      if (k >= s.from && k <= s.to) r0 = s.r0, r1 = s.r1;
    trace.counts.insert(trace.counts.end(), {10.0 - r0 - r1, r0, r1});
  }
  return trace;
}

TEST(Choice, NoResourceAboveQuorumMeansNoChoice) {
  // Five of ten is not more than half.
  const auto trace = make_trace(100, {{0, 99, 5, 5}});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.chosen, -1);
  EXPECT_FALSE(r.target);
  EXPECT_EQ(r.episodes, 0);
  EXPECT_EQ(r.start, 0.0);
  EXPECT_EQ(r.duration, 0.0);
  EXPECT_EQ(r.run_duration, 100.0);
  EXPECT_EQ(r.final_counts, (std::vector<double>{0, 5, 5}));
}

TEST(Choice, ChoiceHeldToTheEndLastsUntilT) {
  const auto trace = make_trace(100, {{0, 29, 2, 2}, {30, 99, 8, 1}});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.chosen, 0);
  EXPECT_TRUE(r.target);
  EXPECT_EQ(r.start, 30.0);
  EXPECT_EQ(r.duration, 70.0);  // T − s
  EXPECT_EQ(r.final_counts, (std::vector<double>{1, 8, 1}));
}

TEST(Choice, LostChoiceEndsAtTheFirstSampleBelowQuorum) {
  // The group gathers on r1 at t = 10, loses it at t = 40 and never regains a quorum.
  const auto trace = make_trace(100, {{10, 39, 1, 7}, {40, 99, 3, 3}});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.chosen, 1);
  EXPECT_FALSE(r.target);
  EXPECT_EQ(r.start, 10.0);
  EXPECT_EQ(r.duration, 30.0);
  EXPECT_EQ(r.episodes, 1);
  EXPECT_EQ(r.final_counts, (std::vector<double>{4, 3, 3}));
}

TEST(Choice, LongerOfTwoEpisodesWinsEvenIfLater) {
  // r1 for 10 s first, then r0 for 40 s.
  const auto trace = make_trace(100, {{5, 14, 0, 6}, {50, 89, 6, 0}});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.episodes, 2);
  EXPECT_EQ(r.chosen, 0);
  EXPECT_EQ(r.start, 50.0);
  EXPECT_EQ(r.duration, 40.0);
}

TEST(Choice, TwoEpisodesOnOneResourceAreNotMerged) {
  // A one-sample dip below quorum splits the stay on r0 into 20 s and 30 s.
  const auto trace = make_trace(100, {{10, 29, 6, 0}, {30, 30, 5, 0}, {31, 60, 6, 0}});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.episodes, 2);
  EXPECT_EQ(r.start, 31.0);
  EXPECT_EQ(r.duration, 30.0);
}

TEST(Choice, EquallyLongEpisodesResolveToTheEarliest) {
  const auto trace = make_trace(100, {{10, 29, 0, 9}, {50, 69, 9, 0}});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.episodes, 2);
  EXPECT_EQ(r.chosen, 1);
  EXPECT_EQ(r.start, 10.0);
  EXPECT_EQ(r.duration, 20.0);
}

TEST(Choice, FirstAndLastRulesPickByStartNotLength) {
  const auto trace = make_trace(100, {{10, 14, 0, 9}, {20, 59, 9, 0}, {70, 79, 0, 6}});
  ChoiceRule first;
  first.episode = EpisodeRule::first;
  ChoiceRule last;
  last.episode = EpisodeRule::last;
  const TrialRecord a = detect_choice(trace, first);
  EXPECT_EQ(a.chosen, 1);
  EXPECT_EQ(a.start, 10.0);
  EXPECT_EQ(a.duration, 5.0);
  const TrialRecord b = detect_choice(trace, last);
  EXPECT_EQ(b.chosen, 1);
  EXPECT_EQ(b.start, 70.0);
  EXPECT_EQ(b.duration, 10.0);
  const TrialRecord c = detect_choice(trace, {});
  EXPECT_EQ(c.chosen, 0);
  EXPECT_EQ(c.duration, 40.0);
}

TEST(Choice, ResourceThatAppearsLateCanOnlyBeChosenAfterItAppears) {
  // The target appears at t = 300 (Figure 5); until then the group sits on r1.
  const auto trace = make_trace(1000, {{50, 349, 0, 8}, {400, 999, 9, 1}}, {300.0, 0.0});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.episodes, 2);
  EXPECT_EQ(r.chosen, 0);
  EXPECT_TRUE(r.target);
  EXPECT_EQ(r.start, 400.0);
  EXPECT_EQ(r.duration, 600.0);
}

TEST(Choice, CountsBeforeAResourceAppearsAreIgnored) {
  // A trace that (wrongly) puts robots on the target before it exists: only t ≥ 300 counts.
  const auto trace = make_trace(1000, {{100, 499, 8, 0}}, {300.0, 0.0});
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.chosen, 0);
  EXPECT_EQ(r.start, 300.0);
  EXPECT_EQ(r.duration, 200.0);
}

TEST(Choice, QuorumIsConfigurableAndStrict) {
  const auto trace = make_trace(100, {{20, 99, 7, 0}});
  ChoiceRule strict;
  strict.quorum = 0.7;  // 7 of 10 is not more than 70%
  EXPECT_EQ(detect_choice(trace, strict).chosen, -1);
  strict.quorum = 0.69;
  EXPECT_EQ(detect_choice(trace, strict).chosen, 0);
}

TEST(Choice, LowQuorumLetsTwoResourcesHoldItAtOnce) {
  // With quorum 0.3 both resources hold it; r1's episode is longer.
  const auto trace = make_trace(100, {{10, 39, 4, 4}, {40, 69, 2, 4}});
  ChoiceRule rule;
  rule.quorum = 0.3;
  const TrialRecord r = detect_choice(trace, rule);
  EXPECT_EQ(r.episodes, 2);
  EXPECT_EQ(r.chosen, 1);
  EXPECT_EQ(r.duration, 60.0);
}

TEST(Choice, SampleAtTEndsTheRun) {
  // Samples at 0, 10, ..., 100 = T: a quorum from t = 60 on lasts 40 s.
  sim::OccupancyTrace trace;
  trace.robots = 10;
  trace.resources = 1;
  trace.target = 0;
  trace.duration = 100;
  trace.appears_at = {0.0};
  for (int k = 0; k <= 10; ++k) {
    trace.times.push_back(10.0 * k);
    const double on = k >= 6 ? 10 : 0;
    trace.counts.insert(trace.counts.end(), {10 - on, on});
  }
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.start, 60.0);
  EXPECT_EQ(r.duration, 40.0);
}

TEST(Choice, EmptyTraceHasNoChoice) {
  sim::OccupancyTrace trace;
  trace.robots = 10;
  trace.resources = 2;
  trace.duration = 3600;
  const TrialRecord r = detect_choice(trace, {});
  EXPECT_EQ(r.chosen, -1);
  EXPECT_EQ(r.final_counts.size(), 3u);
}

TEST(DecisionTime, FirstTimeTheTargetHoldsMostRobots) {
  const auto trace = make_trace(100, {{10, 19, 4, 4}, {20, 29, 6, 0}, {30, 99, 7, 0}});
  EXPECT_EQ(first_time_above(trace, 0), 20.0);
  EXPECT_EQ(first_time_above(trace, 0, 0.65), 30.0);
  EXPECT_EQ(first_time_above(trace, 1), std::nullopt);
}

TEST(AdaptationTime, FirstTimeTheLateTargetOvertakesTheLargeResource) {
  // r0 (the target) appears at t = 300; the group leaves r1 for it from t = 400.
  const auto trace = make_trace(1000, {{0, 399, 0, 8}, {400, 449, 4, 4}, {450, 999, 8, 1}}, {300.0, 0.0});
  EXPECT_EQ(first_time_more(trace, 0, 1), 450.0);
  EXPECT_EQ(first_time_more(trace, 1, 0), 300.0);  // only once both exist
}

TEST(ChoiceRule, QuorumOutsideZeroOneIsRejectedNamingTheField) {
  for (double q : {0.0, 1.0, -0.5, 2.0}) {
    ChoiceRule rule;
    rule.quorum = q;
    try {
      validate(rule);
      FAIL() << "quorum " << q << " accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("choice.quorum"), std::string::npos) << what;
      EXPECT_NE(what.find("(0, 1)"), std::string::npos) << what;
    }
  }
  EXPECT_NO_THROW(validate(ChoiceRule{}));
}

TEST(ChoiceRule, EpisodeRuleNamesRoundTrip) {
  for (EpisodeRule rule : {EpisodeRule::longest, EpisodeRule::first, EpisodeRule::last})
    EXPECT_EQ(parse_episode_rule(to_string(rule)), rule);
  try {
    parse_episode_rule("shortest");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("choice.episode = \"shortest\""), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace swarmtune::fitness
