// The parameter space as data (ga/space.h, docs/parameters.md): the paper's built-in (θ, log10 ρ) decodes
// as before; [[parameters]] tables parse, round-trip and are refused with one message naming the
// file, the field, the value and what is allowed; the GA mutates each gene with its own σ; an
// N-dimensional run writes the extra parameter into every file; the evaluator applies it.

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fitness/evaluator.h"
#include "fitness/protocol.h"
#include "ga/breed.h"
#include "ga/config.h"
#include "ga/run.h"
#include "ga/space.h"
#include "sim/engine.h"
#include "sim/io.h"
#include "sim/rng.h"
#include "tests/ga/fake_objective.h"
#include "tests/ga/space_fixture.h"
#include "tests/support/cli.h"

namespace swarmtune::ga {
namespace {

using ::testing::HasSubstr;

const char* const kThreeParameters = swarmtune::test::kMeanRunDurationParameter;

std::string error_of(const std::string& toml) {
  try {
    parse_ga_config(toml, "space.toml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ParameterSpace, PaperSpaceIsThetaAndLogRhoAndDecodesToTheSameCandidateAsBefore) {
  const GaConfig paper;
  ASSERT_EQ(dimension(paper), 2u);
  EXPECT_EQ(parameter_names(paper), (std::vector<std::string>{"theta", "rho"}));
  const std::vector<Parameter> p = parameters(paper);
  EXPECT_EQ(p[0].gene_lo(), 0.0);
  EXPECT_EQ(p[0].gene_hi(), 1.0);
  EXPECT_EQ(p[0].sigma, 0.1);
  EXPECT_EQ(p[1].scale, Scale::log10);
  EXPECT_EQ(p[1].gene_lo(), 0.0);
  EXPECT_EQ(p[1].gene_hi(), 9.0);
  EXPECT_EQ(p[1].sigma, 1.1);
  EXPECT_EQ(p[1].lo, 1.0);
  EXPECT_EQ(p[1].hi, 1e9);
  sim::Rng rng(42);
  for (int k = 0; k < 1000; ++k) {
    const double theta = rng.uniform();
    const Genotype g{{theta, 9.0 * rng.uniform()}};
    const fitness::Candidate now = decode(g, paper);
    EXPECT_EQ(now.theta, g.genes[0]);
    EXPECT_EQ(now.rho, std::pow(10.0, g.genes[1]));  // bit for bit
    EXPECT_TRUE(now.extra.empty());
    EXPECT_EQ(encode(now, paper).genes[0], g.genes[0]);
  }
  // The paper's [ga] table is what it was: no [[parameters]] written.
  EXPECT_EQ(to_toml(paper).find("[[parameters]]"), std::string::npos);
}

TEST(ParameterSpace, ThreeParameterTableParsesAndRoundTripsThroughItsOwnToml) {
  const GaConfig c = parse_ga_config(kThreeParameters, "space.toml");
  ASSERT_EQ(dimension(c), 3u);
  const Parameter& p = c.declared.at(0);
  EXPECT_EQ(p.name, "mean_run_duration");
  EXPECT_EQ(p.lo, 1.0);
  EXPECT_EQ(p.hi, 20.0);
  EXPECT_EQ(p.default_value, 5.0);
  EXPECT_EQ(p.sigma, 1.9);
  const std::string text = to_toml(c);
  EXPECT_THAT(text, HasSubstr("[[parameters]]\nname = \"mean_run_duration\""));
  EXPECT_EQ(to_toml(parse_ga_config(text, "again")), text);
  const Genotype g{{0.5, 2.0, 7.25}};
  const fitness::Candidate cand = decode(g, c);
  ASSERT_EQ(cand.extra.size(), 1u);
  EXPECT_EQ(cand.extra[0].key, "mean_run_duration");
  EXPECT_EQ(cand.extra[0].value, 7.25);
  EXPECT_EQ(encode(cand, c), g);
}

TEST(ParameterSpace, LogScaleGeneIsLog10OfTheValueAndIntegerValuesRound) {
  const GaConfig c = parse_ga_config(R"(
[[parameters]]
name = "c_ref"
range = [1.0, 100.0]
scale = "log"
default = 22.4
[[parameters]]
name = "back_timeout"
type = "integer"
range = [1, 10]
default = 5
)",
                                     "space.toml");
  ASSERT_EQ(dimension(c), 4u);
  const Parameter& log = c.declared[0];
  EXPECT_DOUBLE_EQ(log.gene_lo(), 0.0);
  EXPECT_DOUBLE_EQ(log.gene_hi(), 2.0);
  EXPECT_DOUBLE_EQ(log.value(1.0), 10.0);
  EXPECT_NEAR(log.sigma, 0.2, 1e-12);  // default σ: a tenth of the gene range
  const Parameter& integer = c.declared[1];
  EXPECT_EQ(integer.value(3.4), 3.0);
  EXPECT_EQ(integer.value(3.6), 4.0);
}

TEST(ParameterSpace, ThetaAndRhoEntriesRedeclareThePaperGenes) {
  const GaConfig c = parse_ga_config(R"(
[[parameters]]
name = "theta"
range = [0.2, 0.9]
sigma = 0.05
[[parameters]]
name = "rho"
range = [10.0, 1e6]
scale = "log"
sigma = 0.5
)",
                                     "space.toml");
  EXPECT_EQ(dimension(c), 2u);
  EXPECT_EQ(c.bounds.theta_min, 0.2);
  EXPECT_EQ(c.bounds.theta_max, 0.9);
  EXPECT_EQ(c.sigma_theta, 0.05);
  EXPECT_DOUBLE_EQ(c.bounds.rho_gene_min, 1.0);
  EXPECT_DOUBLE_EQ(c.bounds.rho_gene_max, 6.0);
  EXPECT_EQ(c.sigma_rho_gene, 0.5);
}

struct BadTable {
  const char* what;
  std::string toml;
  std::vector<std::string> message;  // every piece must be in the one error
};

TEST(ParameterSpace, BadTablesGiveOneErrorNamingTheFileTheFieldTheValueAndWhatIsAllowed) {
  const std::string head = "[[parameters]]\nname = \"mean_run_duration\"\n";
  const std::vector<BadTable> cases = {
      {"unknown key",
       head + "range = [1.0, 2.0]\ndefault = 1.5\nstep = 3\n",
       {"space.toml", "parameters[0].step", "unknown key", "allowed: name, type, range"}},
      {"lo >= hi",
       head + "range = [5.0, 5.0]\ndefault = 5.0\n",
       {"space.toml", "parameters[0] (mean_run_duration).range = [5, 5]", "lo < hi"}},
      {"log with lo <= 0",
       head + "range = [0.0, 5.0]\nscale = \"log\"\ndefault = 1.0\n",
       {"space.toml", ".range = [0, 5]", "log scale needs lo > 0"}},
      {"non-finite", head + "range = [1.0, inf]\ndefault = 2.0\n", {"space.toml", ".range = [1, inf]", "finite"}},
      {"duplicate name",
       head + "range = [1.0, 2.0]\ndefault = 1.5\n" + head + "range = [1.0, 2.0]\ndefault = 1.5\n",
       {"space.toml", "parameters[1].name = 'mean_run_duration'", "declared twice"}},
      {"unknown setting",
       "[[parameters]]\nname = \"wheel_colour\"\nrange = [1.0, 2.0]\ndefault = 1.5\n",
       {"space.toml", "parameters[0].name = 'wheel_colour'", "not a scenario setting", "mean_run_duration"}},
      {"default outside range",
       head + "range = [1.0, 2.0]\ndefault = 3.0\n",
       {"space.toml", ".default = 3", "in the range [1, 2]"}},
      {"missing default", head + "range = [1.0, 2.0]\n", {"space.toml", ".default is missing"}},
      {"negative sigma",
       head + "range = [1.0, 2.0]\ndefault = 1.5\nsigma = -1.0\n",
       {"space.toml", ".sigma = -1", ">= 0"}},
      {"bad scale",
       head + "range = [1.0, 2.0]\ndefault = 1.5\nscale = \"cubic\"\n",
       {"space.toml", ".scale = 'cubic'", "\"linear\" or \"log\""}},
      {"theta outside [0, 1]",
       "[[parameters]]\nname = \"theta\"\nrange = [0.0, 2.0]\n",
       {"space.toml", "parameters[0] (theta).range = [0, 2]", "must lie in [0, 1]"}},
      {"theta twice",
       "[[parameters]]\nname = \"theta\"\nrange = [0.0, 1.0]\n[[parameters]]\nname = \"theta\"\nrange = [0.0, 0.5]\n",
       {"space.toml", "parameters[1].name = 'theta'", "declared twice"}},
      {"range of three",
       head + "range = [1.0, 2.0, 3.0]\ndefault = 1.5\n",
       {"space.toml", ".range = [ 1.0, 2.0, 3.0 ]", "must be [lo, hi], two numbers"}},
      {"not an array", "[parameters]\nname = \"theta\"\n", {"space.toml", "parameters = (a table)", "[[parameters]]"}},
      {"integer range with no whole number",
       "[[parameters]]\nname = \"decision_period\"\ntype = \"integer\"\n"
       "range = [30.2, 30.7]\ndefault = 30.5\n",
       {"space.toml", "parameters[0] (decision_period).range = [30.2, 30.7]", "at least one whole number"}},
      {"a time counted in steps, real",
       "[[parameters]]\nname = \"decision_period\"\nrange = [10.0, 60.0]\ndefault = 30.0\n",
       {"space.toml", "parameters[0] (decision_period).type = \"real\"", "whole number of control steps",
        "type = \"integer\""}},
      {"a switch, real",
       "[[parameters]]\nname = \"leave_per_second\"\nrange = [0.0, 1.0]\ndefault = 0.0\n",
       {"space.toml", "parameters[0] (leave_per_second).type = \"real\"", "a switch (0 or 1)"}},
      {"a switch beyond [0, 1]",
       "[[parameters]]\nname = \"count_walls\"\ntype = \"integer\"\nrange = [0, 2]\ndefault = 0\n",
       {"space.toml", "parameters[0] (count_walls).range = [0, 2]", "a linear range within [0, 1]"}},
  };
  for (const BadTable& c : cases) {
    const std::string error = error_of(c.toml);
    EXPECT_EQ(error.find('\n'), std::string::npos) << c.what << ": " << error;
    for (const std::string& piece : c.message) EXPECT_THAT(error, HasSubstr(piece)) << c.what;
  }
}

TEST(ParameterSpace, MoreThanTheCapOfParametersIsRefused) {
  GaConfig c;
  Parameter p;
  p.name = "mean_run_duration";
  p.lo = 1.0;
  p.hi = 2.0;
  p.default_value = 1.5;
  c.declared.assign(kMaxParameters - 1, p);  // 65 with θ and ρ
  try {
    validate(c);
    FAIL() << "65 parameters accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("65 parameters"));
    EXPECT_THAT(e.what(), HasSubstr("at most 64"));
  }
}

// Per-gene σ: with every gene mutated (p = 1) and far from its bounds, the spread of one
// mutation is each gene's own σ. 20 000 draws: the sample σ's standard error is σ/√(2·20000)
// ≈ 0.5% of σ; the tolerance is 3%.
TEST(ParameterSpace, EachGeneIsMutatedWithItsOwnSigma) {
  GaConfig c = parse_ga_config(R"(
[[parameters]]
name = "mean_run_duration"
range = [0.0, 100.0]
default = 50.0
sigma = 4.0
)",
                               "space.toml");
  c.mutation_probability = 1.0;
  c.reinit_probability = 0.0;
  c.sigma_theta = 0.05;
  const Genotype centre{{0.5, 4.5, 50.0}};
  sim::Rng rng(7);
  const int n = 20000;
  std::vector<double> sum(3, 0.0), squares(3, 0.0);
  for (int k = 0; k < n; ++k) {
    const std::vector<double> child = vary(c, centre, rng).genes;
    const std::vector<double> parent = centre.genes;
    for (std::size_t i = 0; i < 3; ++i) {
      const double d = child[i] - parent[i];
      sum[i] += d;
      squares[i] += d * d;
    }
  }
  const double expected[] = {0.05, 1.1, 4.0};
  for (std::size_t i = 0; i < 3; ++i) {
    const double mean = sum[i] / n;
    const double sd = std::sqrt(squares[i] / n - mean * mean);
    EXPECT_NEAR(sd, expected[i], 0.03 * expected[i]) << "gene " << i;
    EXPECT_NEAR(mean, 0.0, 4.0 * expected[i] / std::sqrt(n)) << "gene " << i;
  }
}

TEST(ParameterSpace, SigmaListSetsEachNamedGeneAndRefusesAnUnknownName) {
  GaConfig c = parse_ga_config(kThreeParameters, "space.toml");
  apply_sigmas(c, "theta=0.2,mean_run_duration=3.5,rho=0.7", "--sigma");
  EXPECT_EQ(c.sigma_theta, 0.2);
  EXPECT_EQ(c.sigma_rho_gene, 0.7);
  EXPECT_EQ(c.declared[0].sigma, 3.5);
  try {
    apply_sigmas(c, "decision_period=1", "--sigma");
    FAIL() << "unknown name accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("--sigma decision_period=1: no parameter 'decision_period'"));
    EXPECT_THAT(e.what(), HasSubstr("theta, rho, mean_run_duration"));
  }
  EXPECT_THROW(apply_sigmas(c, "theta=-1", "--sigma"), std::invalid_argument);
  EXPECT_THROW(apply_sigmas(c, "theta", "--sigma"), std::invalid_argument);
}

TEST(ParameterSpace, InitialPopulationDrawsEveryExtraGeneWithinItsRange) {
  GaConfig c = parse_ga_config(kThreeParameters, "space.toml");
  c.population = 200;
  sim::Rng rng(3);
  double lo = 1e9, hi = -1e9;
  for (const Genotype& g : initial_population(c, rng)) {
    ASSERT_EQ(g.genes.size(), 3u);
    EXPECT_TRUE(within(g, c));
    lo = std::min(lo, g.genes[2]);
    hi = std::max(hi, g.genes[2]);
  }
  EXPECT_LT(lo, 3.0);  // spread over [1, 20], not stuck at a default
  EXPECT_GT(hi, 18.0);
}

class SpaceRun : public test::TempDirTest {
 protected:
  SpaceRun() : TempDirTest("swarmtune_space_") {}
};

TEST_F(SpaceRun, ThreeParameterRunWritesTheExtraParameterIntoEveryFileAndResumesExactly) {
  RunSpec spec;
  spec.ga = parse_ga_config(kThreeParameters, "space.toml");
  spec.ga.population = 8;
  spec.ga.generations = 3;
  spec.ga.reevaluate_top = 2;
  spec.ga.hall_of_fame = 2;
  spec.out_dir = dir("run");
  spec.protocol_toml = "name = 'fake'\n";
  const Objective objective = testing::fake_objective();
  run_evolution(spec, objective, objective);

  const std::vector<std::string> rows = test::lines(test::slurp(dir_ / "run" / "generations.csv"));
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].rfind("generation,best_theta,best_rho,best_mean_run_duration,best_fitness,", 0), 0u) << rows[0];
  for (const std::string& row : rows) EXPECT_EQ(std::count(row.begin(), row.end(), ','), 14) << row;
  for (const std::string& line : test::lines(test::slurp(dir_ / "run" / "evaluations.jsonl"))) {
    const nlohmann::json j = nlohmann::json::parse(line);
    ASSERT_TRUE(j.contains("mean_run_duration")) << line;
    EXPECT_GE(j["mean_run_duration"].get<double>(), 1.0);
    EXPECT_LE(j["mean_run_duration"].get<double>(), 20.0);
  }
  const nlohmann::json best = nlohmann::json::parse(test::slurp(dir_ / "run" / "best.json"));
  ASSERT_TRUE(best.contains("mean_run_duration"));
  EXPECT_EQ(parse_best_json(test::slurp(dir_ / "run" / "best.json"), "best.json", spec.ga).extra.at(0).value,
            best["mean_run_duration"].get<double>());
  const nlohmann::json checkpoint = nlohmann::json::parse(test::slurp(dir_ / "run" / "checkpoint.json"));
  EXPECT_EQ(checkpoint["population"][0].size(), 3u);
  EXPECT_THAT(test::slurp(dir_ / "run" / "config.toml"), HasSubstr("name = \"mean_run_duration\""));
  EXPECT_EQ(read_stored_run(dir("run")).ga.declared.size(), 1u);

  // Two generations, then extended to three, give the same bytes as three at once.
  RunSpec part = spec;
  part.out_dir = dir("part");
  part.ga.generations = 2;
  run_evolution(part, objective, objective);
  part.ga.generations = 3;
  part.resume = true;
  run_evolution(part, objective, objective);
  const auto without_wall = [](const std::string& csv) {
    std::string out;
    for (const std::string& line : test::lines(csv)) out += line.substr(0, line.rfind(',')) + "\n";
    return out;
  };
  EXPECT_EQ(without_wall(test::slurp(dir_ / "part" / "generations.csv")),
            without_wall(test::slurp(dir_ / "run" / "generations.csv")));
  EXPECT_EQ(test::slurp(dir_ / "part" / "evaluations.jsonl"), test::slurp(dir_ / "run" / "evaluations.jsonl"));
}

fitness::Protocol small_protocol() {
  return fitness::load_protocol(std::string(SWARMTUNE_SOURCE_DIR) + "/tests/support/small_protocol.toml");
}

TEST(SpaceEvaluation, TheEvaluatorAppliesExtraSettingsToTheScenario) {
  fitness::Evaluator evaluator(sim::robot_engine(), small_protocol(), {.seed = 5, .threads = 2});
  const fitness::Candidate paper{1.0, 600.0};
  fitness::Candidate fast_turns = paper;
  fast_turns.extra = {{"mean_run_duration", 0.5}};
  const fitness::Evaluation a = evaluator.evaluate_one(paper, 0);
  const fitness::Evaluation b = evaluator.evaluate_one(fast_turns, 0);
  ASSERT_TRUE(a.valid && b.valid) << b.error;
  // The same trial seeds: any difference comes from the setting reaching the simulation.
  bool differs = false;
  for (std::size_t t = 0; t < a.trials.size(); ++t)
    differs = differs || a.trials[t].final_counts != b.trials[t].final_counts || a.trials[t].start != b.trials[t].start;
  EXPECT_TRUE(differs);
  // A setting that makes the scenario invalid is an invalid evaluation, not a crash.
  fitness::Candidate bad = paper;
  bad.extra = {{"decision_period", 30.05}};
  const fitness::Evaluation c = evaluator.evaluate_one(bad, 0);
  EXPECT_FALSE(c.valid);
  EXPECT_THAT(c.error, HasSubstr("decision_period"));
}

}  // namespace
}  // namespace swarmtune::ga
