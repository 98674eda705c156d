// End to end: every `swarmtune experiment NAME --quick` runs into a temporary folder and leaves
// the CSV and summary.json it promises, with sane contents (shares in [0, 1], columns present,
// the same bytes at 1 and 2 threads, a rerun reuses the finished points). Plus the bad flags.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim/model/figure1.h"
#include "sim/readings.h"
#include "sim/scenario.h"
#include "tests/support/cli.h"

namespace {

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;
using swarmtune::test::csv_cells;
using swarmtune::test::Result;
using swarmtune::test::run;
using swarmtune::test::slurp;

// A CSV as a header and rows of named fields.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

Csv read_csv(const fs::path& p) {
  Csv csv;
  std::istringstream in(slurp(p));
  std::string line;
  if (!std::getline(in, line)) return csv;
  csv.header = csv_cells(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> fields = csv_cells(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < fields.size() && i < csv.header.size(); ++i) row[csv.header[i]] = fields[i];
    csv.rows.push_back(row);
  }
  return csv;
}

double num(const std::string& s) { return s == "inf" ? INFINITY : s == "nan" ? NAN : std::stod(s); }

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

class Experiment : public swarmtune::test::TempDirTest {
 protected:
  Experiment() : TempDirTest("swarmtune_exp_") {}
  Result quick(const std::string& name, const std::string& sub, const std::string& extra = "") {
    return run("experiment " + name + " --quick --threads 2 --out '" + (dir_ / sub).string() + "' " + extra);
  }
};

TEST_F(Experiment, Fig4abWritesMedianAndCiPerSeriesOverTime) {
  const Result r = quick("fig4ab", "a");
  ASSERT_EQ(r.status, 0) << r.output;
  const Csv csv = read_csv(dir_ / "a/fig4ab.csv");
  EXPECT_EQ(csv.header,
            (std::vector<std::string>{"set", "theta", "rho", "t", "series", "median", "ci_low", "ci_high", "mean"}));
  ASSERT_EQ(csv.rows.size(), 3u * 11u) << "t = 0, 30, ..., 300 s for outside, target, large";
  for (const auto& row : csv.rows) {
    EXPECT_EQ(row.at("set"), "paper");
    EXPECT_LE(num(row.at("ci_low")), num(row.at("median")));
    EXPECT_LE(num(row.at("median")), num(row.at("ci_high")));
    EXPECT_GE(num(row.at("ci_low")), 0.0);
    EXPECT_LE(num(row.at("ci_high")), 10.0);
  }
  EXPECT_EQ(csv.rows[0].at("series"), "outside");
  EXPECT_EQ(csv.rows[0].at("median"), "10") << "everyone starts outside";
  const auto s = summary(dir_ / "a");
  const auto& p = s["results"]["paper"];
  EXPECT_EQ(p["chose_target"].get<int>() + p["chose_large"].get<int>() + p["ties"].get<int>(), 6);
  EXPECT_GE(p["share_target"].get<double>(), 0.0);
  EXPECT_LE(p["share_target"].get<double>(), 1.0);
  EXPECT_THAT(s["ga_params"].get<std::string>(), HasSubstr("absent"));
  EXPECT_EQ(read_csv(dir_ / "a/fig4ab_trials.csv").rows.size(), 6u);
}

TEST_F(Experiment, Fig4abIsByteIdenticalAtOneAndTwoThreads) {
  ASSERT_EQ(quick("fig4ab", "two").status, 0);
  const Result one = run("experiment fig4ab --quick --threads 1 --out '" + (dir_ / "one").string() + "'");
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_EQ(slurp(dir_ / "one/fig4ab.csv"), slurp(dir_ / "two/fig4ab.csv"));
  EXPECT_EQ(slurp(dir_ / "one/fig4ab_trials.csv"), slurp(dir_ / "two/fig4ab_trials.csv"));
}

TEST_F(Experiment, ParamsFromAddsTheGaSetSideBySide) {
  std::ofstream(dir_ / "best.json") << R"({"theta": 0.8, "rho": 1000.0, "fitness": 0.5})";
  const Result r = quick("fig4ab", "ga", "--params-from '" + (dir_ / "best.json").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto s = summary(dir_ / "ga");
  ASSERT_TRUE(s["results"].contains("ga"));
  EXPECT_DOUBLE_EQ(s["results"]["ga"]["rho"].get<double>(), 1000.0);
  EXPECT_EQ(read_csv(dir_ / "ga/fig4ab.csv").rows.size(), 2u * 3u * 11u);
}

TEST_F(Experiment, Fig5abReportsTheAdaptationTime) {
  const Result r = quick("fig5ab", "b");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto a = summary(dir_ / "b")["results"]["paper"]["adaptation_time_s"];
  EXPECT_EQ(a["adapted"].get<int>() + a["never"].get<int>(), 6);
  // The summary's counts and mean are the trials file's: recounted here from its per-trial
  // adaptation times ("inf" for a group that never adapted). The quick run is short enough that
  // none may adapt; then the mean and the median must be null, not a number.
  int adapted = 0, never = 0;
  double sum = 0.0;
  for (const auto& row : read_csv(dir_ / "b/fig5ab_trials.csv").rows) {
    if (row.at("set") != "paper") continue;
    const double t = num(row.at("adaptation_time_s"));
    if (std::isinf(t)) {
      ++never;
      continue;
    }
    ++adapted;
    EXPECT_GT(t, 0.0);
    sum += t;
  }
  EXPECT_EQ(a["adapted"].get<int>(), adapted);
  EXPECT_EQ(a["never"].get<int>(), never);
  if (adapted == 0) {
    EXPECT_TRUE(a["mean_of_adapted"].is_null());
    EXPECT_TRUE(a["median"].is_null());
  } else {
    EXPECT_NEAR(a["mean_of_adapted"].get<double>(), sum / adapted, 1e-9);
  }
  // Before 300 s the target does not exist: nobody is on it.
  for (const auto& row : read_csv(dir_ / "b/fig5ab.csv").rows)
    if (row.at("series") == "target" && num(row.at("t")) < 300.0) {
      EXPECT_EQ(row.at("ci_high"), "0");
    }
}

TEST_F(Experiment, Fig4cSharesAreFractionsAndARerunReusesEveryPoint) {
  const Result r = quick("fig4c", "c");
  ASSERT_EQ(r.status, 0) << r.output;
  const Csv inset = read_csv(dir_ / "c/fig4c_inset.csv");
  ASSERT_EQ(inset.rows.size(), 4u) << "3 log-spaced ratios (0.25, 1, 4) + 1.5";
  for (const auto& row : inset.rows) {
    EXPECT_GE(num(row.at("share")), 0.0);
    EXPECT_LE(num(row.at("share")), 1.0);
    EXPECT_GE(num(row.at("p_value")), 0.0);
    EXPECT_LE(num(row.at("p_value")), 1.0);
    EXPECT_EQ(std::stoi(row.at("target")) + std::stoi(row.at("other")) + std::stoi(row.at("ties")), 6);
  }
  const Csv main = read_csv(dir_ / "c/fig4c_main_summary.csv");
  EXPECT_EQ(main.rows.size(), 2u);
  const std::string before = slurp(dir_ / "c/fig4c_main.csv");
  const Result again = quick("fig4c", "c");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(slurp(dir_ / "c/fig4c_main.csv"), before);
  EXPECT_EQ(summary(dir_ / "c")["reused_points"].get<int>(),
            static_cast<int>(inset.rows.size() + read_csv(dir_ / "c/fig4c_main.csv").rows.size()));
  EXPECT_THAT(again.output, ::testing::Not(HasSubstr("runs,"))) << "no simulation ran the second time";
}

// --shard I/N runs every point's trials i = I mod N into one file; --merge-trials joins the N
// files and writes what one process writes. A missing or foreign shard, or a damaged line, is
// one error naming it.
TEST_F(Experiment, ShardsJoinedByMergeTrialsWriteTheSingleProcessFiles) {
  for (const std::string name : {"fig4c", "fig4d", "fig5c"}) {
    const std::string flags = "experiment " + name + " --quick --seed 3 --threads 1 --out ";
    ASSERT_EQ(run(flags + "'" + (dir_ / (name + "-one")).string() + "'").status, 0);
    std::string files;
    for (int i = 0; i < 3; ++i) {
      const Result shard =
          run(flags + "'" + (dir_ / (name + "-shards")).string() + "' --shard " + std::to_string(i) + "/3");
      ASSERT_EQ(shard.status, 0) << shard.output;
      const fs::path file = dir_ / (name + "-shards") / (name + ".trials-" + std::to_string(i) + "-of-3.jsonl");
      EXPECT_THAT(shard.output, HasSubstr("wrote " + file.string()));
      files += " '" + file.string() + "'";
    }
    // Only the shard files are left: the scratch folders the figure ran in are gone.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_ / (name + "-shards")), fs::directory_iterator()), 3) << name;
    const Result merged = run(flags + "'" + (dir_ / (name + "-merged")).string() + "' --merge-trials" + files);
    ASSERT_EQ(merged.status, 0) << merged.output;
    EXPECT_THAT(merged.output, HasSubstr("from the shard files"));
    int compared = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(dir_ / (name + "-one"))) {
      EXPECT_EQ(slurp(e.path()), slurp(dir_ / (name + "-merged") / e.path().filename())) << name << ": " << e.path();
      ++compared;
    }
    EXPECT_GE(compared, 3) << name;
  }
  const std::string shards = (dir_ / "fig4d-shards").string();
  const std::string two =
      " --merge-trials '" + shards + "/fig4d.trials-0-of-3.jsonl' '" + shards + "/fig4d.trials-1-of-3.jsonl'";
  const Result missing = run("experiment fig4d --quick --seed 3 --out '" + (dir_ / "m1").string() + "'" + two);
  EXPECT_EQ(missing.status, 2);
  EXPECT_THAT(missing.output,
              HasSubstr("--merge-trials: the shard files hold 3 of the 4 trials of fig4d: [paper] N = 10"));
  const Result foreign = run("experiment fig4d --quick --seed 4 --out '" + (dir_ / "m2").string() + "'" + two + " '" +
                             shards + "/fig4d.trials-2-of-3.jsonl'");
  EXPECT_EQ(foreign.status, 2);
  EXPECT_THAT(foreign.output, HasSubstr("hold 0 of the 4 trials"));
  std::string text = slurp(dir_ / "fig4d-shards/fig4d.trials-2-of-3.jsonl");
  text.replace(text.find("\"values\":[\""), 11, "\"values\":[\"x");
  std::ofstream(dir_ / "bad.jsonl") << text;
  const Result bad = run("experiment fig4d --quick --seed 3 --out '" + (dir_ / "m3").string() + "' --merge-trials '" +
                         (dir_ / "bad.jsonl").string() + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, ::testing::ContainsRegex("bad.jsonl: line 1: values\\[0\\] = 'x[^']*': not a number"));
  const Result table = run("experiment table1 --quick --shard 0/2 --out '" + (dir_ / "m4").string() + "'");
  EXPECT_EQ(table.status, 2);
  EXPECT_THAT(table.output, HasSubstr("--shard: table1 splits only fig4c, fig4d and fig5c"));
}

TEST_F(Experiment, Fig4dAndFig5cWriteOneRowPerGroupSizeWithCensoring) {
  for (const std::string name : {"fig4d", "fig5c"}) {
    const Result r = quick(name, name);
    ASSERT_EQ(r.status, 0) << r.output;
    const Csv csv = read_csv(dir_ / name / (name + ".csv"));
    ASSERT_EQ(csv.rows.size(), 2u) << name;
    for (const auto& row : csv.rows) {
      EXPECT_EQ(std::stoi(row.at("reached")) + std::stoi(row.at("censored")), 4) << name;
      const std::string times = row.at("times_s");
      EXPECT_EQ(std::count(times.begin(), times.end(), ';'), 3) << name;
    }
    EXPECT_TRUE(summary(dir_ / name).contains("censoring")) << name;
  }
  EXPECT_EQ(read_csv(dir_ / "fig5c/fig5c.csv").rows[1].at("appears_at_s"), "400.40000000000003")
      << "300 s x 4804.6 / 3600, on the 0.1 s step";
}

TEST_F(Experiment, Table1SearchSharesAreFractions) {
  const Result r = quick("table1", "t");
  ASSERT_EQ(r.status, 0) << r.output;
  const Csv csv = read_csv(dir_ / "t/table1.csv");
  ASSERT_EQ(csv.rows.size(), 4u) << "2 sizes x (both resources, target only)";
  for (const auto& row : csv.rows) {
    EXPECT_GE(num(row.at("search_share_mean")), 0.0);
    EXPECT_LE(num(row.at("search_share_mean")), 1.0);
    EXPECT_NEAR(num(row.at("target_radius")), num(row.at("paper_target_radius")), 1e-9);
  }
}

TEST_F(Experiment, Fig1DelegatesToTheModel) {
  const Result r = quick("fig1", "f");
  ASSERT_EQ(r.status, 0) << r.output;
  const Csv csv = read_csv(dir_ / "f/fig1.csv");
  EXPECT_EQ(csv.rows.size(), 5u);
  // The same sweep run here on the model directly, with the settings and seed the run recorded,
  // writes the same bytes: the experiment adds nothing to the model's numbers.
  const nlohmann::json s = summary(dir_ / "f");
  const nlohmann::json& set = s.at("settings");
  swarmtune::sim::model::Figure1Config config;
  config.robots = set.at("robots").get<int>();
  config.trials = set.at("trials").get<int>();
  config.points = set.at("points").get<int>();
  config.ratio_min = set.at("ratio_min").get<double>();
  config.ratio_max = set.at("ratio_max").get<double>();
  config.duration = set.at("duration").get<double>();
  config.theta = set.at("theta").get<double>();
  config.rho = set.at("rho").get<double>();
  config.mu = set.at("mu").get<double>();
  config.seed = s.at("seed").get<std::uint64_t>();
  config.threads = 1;
  EXPECT_EQ(config.trials, 20);  // the [quick] table's
  EXPECT_EQ(slurp(dir_ / "f/fig1.csv"),
            swarmtune::sim::model::figure1_csv(config, swarmtune::sim::model::figure1_sweep(config)));
}

// Every number a figure draws, from the plot script's $SWARMTUNE_PLOT_VALUES file: the y values of
// its lines and the cells of its images.
std::vector<double> plotted_numbers(const fs::path& values) {
  const nlohmann::json j = nlohmann::json::parse(slurp(values));
  std::vector<double> out;
  for (const auto& line : j.at("lines"))
    for (const auto& y : line.at("y"))
      if (!y.is_null()) out.push_back(y.get<double>());
  for (const auto& image : j.at("images"))
    for (const auto& v : image.at("values"))
      if (!v.is_null()) out.push_back(v.get<double>());
  return out;
}

// Each finite value of the table is drawn: some line or image cell holds it (to rounding).
void expect_drawn(const std::vector<double>& drawn, const std::vector<double>& table, const std::string& what) {
  int finite = 0;
  for (double v : table) {
    if (!std::isfinite(v)) continue;
    ++finite;
    const bool found = std::any_of(drawn.begin(), drawn.end(),
                                   [v](double d) { return std::fabs(d - v) <= 1e-12 * std::max(1.0, std::fabs(v)); });
    EXPECT_TRUE(found) << what << ": " << v << " is in the table but not in the picture";
  }
  EXPECT_GT(finite, 0) << what << ": nothing to compare";
}

// Column `name` of the table's rows; the time courses draw the robots on the resources, so their
// "outside" series (in the table too) is left out.
std::vector<double> column(const Csv& csv, const std::string& name) {
  std::vector<double> out;
  for (const auto& row : csv.rows)
    if (!row.contains("series") || row.at("series") != "outside") out.push_back(num(row.at(name)));
  return out;
}

TEST_F(Experiment, PlotScriptDrawsEveryQuickExperimentsTableValues) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 has no matplotlib";
  // The table and column each picture is drawn from (Figure 4C: its inset's shares).
  const std::map<std::string, std::pair<std::string, std::string>> drawn_from = {
      {"fig4ab", {"fig4ab.csv", "median"}},     {"fig5ab", {"fig5ab.csv", "median"}},
      {"fig4c", {"fig4c_inset.csv", "share"}},  {"fig4d", {"fig4d.csv", "median_s"}},
      {"fig5c", {"fig5c.csv", "median_s"}},     {"table1", {"table1.csv", "search_share_median"}},
      {"fig1", {"fig1.csv", "share_resource1"}}};
  for (const auto& [name, from] : drawn_from) {
    const fs::path values = dir_ / (name + "_values.json");
    ::setenv("SWARMTUNE_PLOT_VALUES", values.c_str(), 1);
    const Result r = quick(name, name, "--plot");
    ::unsetenv("SWARMTUNE_PLOT_VALUES");
    ASSERT_EQ(r.status, 0) << name << ": " << r.output;
    EXPECT_GT(fs::file_size(dir_ / name / (name + ".png")), 1000u) << name;
    ASSERT_TRUE(fs::exists(values)) << name;
    expect_drawn(plotted_numbers(values), column(read_csv(dir_ / name / from.first), from.second),
                 name + " " + from.first + " " + from.second);
  }
  const fs::path values = dir_ / "target_size_values.json";
  ::setenv("SWARMTUNE_PLOT_VALUES", values.c_str(), 1);
  const Result t = quick("target-size", "target-size", "--plot");
  ::unsetenv("SWARMTUNE_PLOT_VALUES");
  ASSERT_EQ(t.status, 0) << t.output;
  EXPECT_GT(fs::file_size(dir_ / "target-size" / "target_size.png"), 1000u);
  // Its heatmap: the share of trials each radius of a pair is chosen.
  std::vector<double> shares;
  for (const auto& row : read_csv(dir_ / "target-size" / "target_size_pairs.csv").rows) {
    shares.push_back(num(row.at("wins_a")) / num(row.at("trials")));
    shares.push_back(num(row.at("wins_b")) / num(row.at("trials")));
  }
  expect_drawn(plotted_numbers(values), shares, "target-size target_size_pairs.csv wins / trials");
  // A table without the columns the picture needs is named, not drawn as a flat line.
  { std::ofstream(dir_ / "fig1" / "fig1.csv") << "robots,ratio,share1\n10,0.1,1\n"; }
  const Result wrong = swarmtune::test::shell("/usr/bin/python3 '" + std::string(SWARMTUNE_SOURCE_DIR) +
                                              "/experiments/plot_experiments.py' fig1 '" + dir("fig1") + "'");
  EXPECT_NE(wrong.status, 0);
  EXPECT_THAT(wrong.output, HasSubstr("fig1.csv: no column radius1_m"));
}

TEST_F(Experiment, TargetSizeOffersEveryPairAndNamesOnePreferredRadius) {
  const Result r = quick("target-size", "t");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("preferred radius"));
  const Csv csv = read_csv(dir_ / "t/target_size.csv");
  ASSERT_EQ(csv.rows.size(), 3u) << "[quick]: factors 0.6, 1, 1.8 of 0.25 m for N = 10";
  int preferred = 0;
  for (const auto& row : csv.rows) {
    preferred += row.at("preferred") == "1";
    EXPECT_EQ(row.at("robots"), "10");
    EXPECT_GE(num(row.at("worst_share")), 0.0);
    EXPECT_LE(num(row.at("worst_share")), num(row.at("mean_share")) + 1e-12);
  }
  EXPECT_EQ(preferred, 1);
  EXPECT_EQ(csv.rows[0].at("radius"), "0.15");
  EXPECT_EQ(csv.rows[2].at("radius"), "0.45");
  const Csv pairs = read_csv(dir_ / "t/target_size_pairs.csv");
  ASSERT_EQ(pairs.rows.size(), 3u);
  for (const auto& row : pairs.rows) EXPECT_EQ(num(row.at("wins_a")) + num(row.at("wins_b")), num(row.at("decided")));
  const auto s = summary(dir_ / "t");
  const auto& n10 = s["results"]["paper"][0];
  EXPECT_EQ(n10["robots"].get<int>(), 10);
  EXPECT_EQ(n10["paper_target_radius"].get<double>(), 0.25);
  EXPECT_NEAR(n10["derived_over_paper"].get<double>() * 0.25, n10["derived_target_radius"].get<double>(), 1e-9);
}

TEST_F(Experiment, TargetsDerivedScalesEveryRadiusAndNamesAMissingGroup) {
  const fs::path derived = dir_ / "derived.json";
  {
    std::ofstream f(derived);
    f << R"({"results": {"paper": [{"robots": 10, "derived_over_paper": 1.4}]}})";
  }
  const Result paper = quick("fig4ab", "paper");
  ASSERT_EQ(paper.status, 0) << paper.output;
  const Result scaled = quick("fig4ab", "derived", "--targets derived --targets-from '" + derived.string() + "'");
  ASSERT_EQ(scaled.status, 0) << scaled.output;
  EXPECT_THAT(summary(dir_ / "derived")["command"].get<std::string>(), HasSubstr("--targets derived"));
  EXPECT_NE(slurp(dir_ / "paper/fig4ab_trials.csv"), slurp(dir_ / "derived/fig4ab_trials.csv"))
      << "radii × 1.4 change the runs";
  // Without --targets-from: the committed results/target-size/summary.json, from any folder.
  const Result shipped =
      swarmtune::test::shell("cd '" + dir_.string() + "' && '" + SWARMTUNE_BINARY +
                             "' experiment fig4ab --quick --threads 1 --targets derived --out elsewhere");
  ASSERT_EQ(shipped.status, 0) << shipped.output;
  EXPECT_THAT(summary(dir_ / "elsewhere")["command"].get<std::string>(), HasSubstr("results/target-size/summary.json"));
  // table1 --quick runs N = 10 and 100; the file has only 10.
  Result r = quick("table1", "t1", "--targets derived --targets-from '" + derived.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("has no derived target for 100 robots"));
  r = quick("fig4ab", "bad", "--targets ours");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--targets = ours: must be paper or derived"));
  {
    std::ofstream f(derived);
    f << R"({"results": {"paper": [{"robots": 10, "derived_over_paper": -1}]}})";
  }
  r = quick("fig4ab", "neg", "--targets derived --targets-from '" + derived.string() + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("derived_over_paper = -1: must be in (0, 100]"));
}

// Runs `args` with the working directory set to `cwd` (the commands' default outputs are relative).
Result run_in(const fs::path& cwd, const std::string& args) {
  const fs::path before = fs::current_path();
  fs::current_path(cwd);
  Result r = run(args);
  fs::current_path(before);
  return r;
}

TEST_F(Experiment, ReadingsRunEveryScenarioOnANamedSetWithItsController) {
  ASSERT_EQ(quick("fig4ab", "default").status, 0);
  // The calibrated readings are the default (the shipped scenarios name them): the same trials,
  // byte for byte, and the baseline set is θ = 1 with their ρ*.
  Result r = quick("fig4ab", "calibrated", "--readings calibrated");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "calibrated/fig4ab_trials.csv"), slurp(dir_ / "default/fig4ab_trials.csv"));
  const Csv trials = read_csv(dir_ / "default/fig4ab_trials.csv");
  ASSERT_FALSE(trials.rows.empty());
  EXPECT_EQ(num(trials.rows[0].at("theta")), 1.0);
  EXPECT_EQ(num(trials.rows[0].at("rho")), swarmtune::sim::readings_preset("calibrated").value("rho"));
  EXPECT_THAT(summary(dir_ / "default")["command"].get<std::string>(), Not(HasSubstr("--readings")));
  EXPECT_EQ(summary(dir_ / "default")["parameter_sets"][0]["readings"], "calibrated");
  EXPECT_EQ(summary(dir_ / "default")["parameter_sets"][0]["rho"].get<double>(), num(trials.rows[0].at("rho")));
  EXPECT_THAT(summary(dir_ / "default")["ga_params"].get<std::string>(), Not(HasSubstr("600")));
  // The present ones change the runs, with the paper's θ = 1, ρ = 600, and the command says so.
  r = quick("fig4ab", "present", "--readings present");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(slurp(dir_ / "present/fig4ab_trials.csv"), slurp(dir_ / "default/fig4ab_trials.csv"));
  EXPECT_EQ(num(read_csv(dir_ / "present/fig4ab_trials.csv").rows.at(0).at("rho")), 600.0);
  EXPECT_THAT(summary(dir_ / "present")["command"].get<std::string>(), HasSubstr("--readings present"));
  // --rho still wins over the preset's.
  r = quick("fig4ab", "rho", "--readings calibrated --theta 1 --rho 50");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(num(read_csv(dir_ / "rho/fig4ab_trials.csv").rows.at(0).at("rho")), 50.0);
  // A resumable table made on one set of readings is not reused under another.
  ASSERT_EQ(quick("fig4c", "c").status, 0);
  r = quick("fig4c", "c", "--readings present");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("readings: \"calibrated\" in the file, \"present\" now"));
  r = quick("fig4ab", "bad", "--readings fitted");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--readings = \"fitted\": must be one of \"present\", \"calibrated\""));
  r = quick("fig1", "model", "--readings calibrated");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("fig1 is the paper's model"));
}

TEST_F(Experiment, DefaultOutputIsOutNameNeverResults) {
  const Result r = run_in(dir_, "experiment fig1 --quick --threads 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "out/fig1/fig1.csv")) << r.output;
  const Result model = run_in(dir_, "model fig1 --trials 4 --points 3 --bifurcation-points 3");
  ASSERT_EQ(model.status, 0) << model.output;
  EXPECT_TRUE(fs::exists(dir_ / "out/fig1/bifurcation.csv")) << model.output;
  EXPECT_FALSE(fs::exists(dir_ / "results")) << "results/ is written only when --out names it";
}

// A run file of our own beside a link to the shipped scenarios (its paths are relative to it).
fs::path own_run_file(const fs::path& dir, const std::string& name, const std::string& from, const std::string& to) {
  fs::create_directories(dir / "runs");
  if (!fs::exists(dir / "scenarios"))
    fs::create_directory_symlink(fs::path(SWARMTUNE_SOURCE_DIR) / "experiments/scenarios", dir / "scenarios");
  std::string text = slurp(fs::path(SWARMTUNE_SOURCE_DIR) / "experiments/runs" / (name + ".toml"));
  if (!from.empty()) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const fs::path file = dir / "runs" / (name + "_" + std::to_string(std::hash<std::string>{}(to)) + ".toml");
  std::ofstream(file) << text;
  return file;
}

TEST_F(Experiment, AResumedTableRefusesRowsMadeWithOtherSettings) {
  ASSERT_EQ(quick("fig4c", "c").status, 0);
  const std::string before = slurp(dir_ / "c/fig4c_inset.csv");
  // Other trials per point: refused, naming the setting, and the table is left as it was.
  const fs::path fewer = own_run_file(dir_, "fig4c", "inset_trials = 6", "inset_trials = 5");
  Result r = quick("fig4c", "c", "--config '" + fewer.string() + "'");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("fig4c_inset.csv: its rows were made with other settings (inset_trials: 6 in "
                                  "the file, 5 now)"));
  EXPECT_EQ(slurp(dir_ / "c/fig4c_inset.csv"), before);
  // Another seed: refused too.
  r = quick("fig4c", "c", "--seed 2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("seed: 1 in the file, 2 now"));
  // One more point in the sweep: the others are reused and the new one added.
  const fs::path more = own_run_file(dir_, "fig4c", "inset_extra_ratios = [1.5]", "inset_extra_ratios = [1.5, 2.0]");
  r = quick("fig4c", "c", "--config '" + more.string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_csv(dir_ / "c/fig4c_inset.csv").rows.size(), 5u);
  // A table without its settings record (an older version's) is refused rather than trusted.
  fs::remove(dir_ / "c/fig4c_inset.csv.settings.json");
  r = quick("fig4c", "c");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("no readable fig4c_inset.csv.settings.json"));
}

TEST(ExperimentFlags, BadNamesAndFlagsAreOneLineNamingThem) {
  Result r = run("experiment fig9");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("experiment = fig9: unknown; valid: fig4ab"));
  r = run("experiment fig4ab --theta 1.5 --rho 600");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--theta = 1.5"));
  r = run("experiment fig4ab --theta 0.5");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("--theta and --rho go together"));
  r = run("experiment fig4ab --params-from /nonexistent/best.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent/best.json"));
}

}  // namespace

namespace {

class FitSim : public swarmtune::test::TempDirTest {
 protected:
  FitSim() : TempDirTest("swarmtune_fitsim_") {}
};

std::size_t line_count(const fs::path& p) {
  std::istringstream in(slurp(p));
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST_F(FitSim, QuickRunConfirmsItsAnswerOnFreshSeedsAndResumesToTheSameBytes) {
  const Result r = run("fit-sim --quick --threads 1 --out '" + dir("fit") + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("best: theta = 1, rho* = "));
  EXPECT_THAT(r.output, HasSubstr("targets met on fresh seeds"));
  const nlohmann::json s = summary(dir_ / "fit");
  EXPECT_EQ(s["theta"], 1.0);
  EXPECT_GE(s["rho"].get<double>(), 1.0);
  EXPECT_LE(s["rho"].get<double>(), 1e9);
  EXPECT_EQ(s["confirmation"]["terms"].size(), 10u);
  EXPECT_TRUE(s["readings"].contains("count_range"));
  EXPECT_TRUE(s["readings"].contains("leave_per_second"));
  EXPECT_EQ(s["rho_conventions"].size(), 3u);
  // 4 candidates × 2 generations trained, then the 4 finalists confirmed.
  EXPECT_EQ(line_count(dir_ / "fit" / "points.jsonl"), 12u);
  for (const char* file : {"config.toml", "generations.csv", "evaluations.jsonl", "checkpoint.json", "best.json"})
    EXPECT_TRUE(fs::exists(dir_ / "fit" / file)) << file;
  // A straight 2-generation run equals 1 generation resumed to 2.
  ASSERT_EQ(run("fit-sim --quick --threads 2 --generations 1 --out '" + dir("split") + "'").status, 0);
  const Result resumed = run("fit-sim --quick --threads 2 --generations 2 --resume --out '" + dir("split") + "'");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(slurp(dir_ / "split" / "evaluations.jsonl"), slurp(dir_ / "fit" / "evaluations.jsonl"));
  EXPECT_EQ(slurp(dir_ / "split" / "best.json"), slurp(dir_ / "fit" / "best.json"));
  const Result fresh = run("fit-sim --quick --out '" + dir("fit") + "'");
  EXPECT_EQ(fresh.status, 2) << "a fresh run never replaces one unasked";
  EXPECT_THAT(fresh.output, HasSubstr("already holds a run"));
  const Result again = run("fit-sim --quick --resume --out '" + dir("fit") + "'");
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("the calibration is complete"));
  // The picture: drawn from points.jsonl; a damaged file is named and draws nothing. (The split
  // run holds 16 lines: each of its two runs trained a generation and confirmed its finalists.)
  const std::string plot =
      "/usr/bin/python3 '" + std::string(SWARMTUNE_SOURCE_DIR) + "/experiments/plot_calibration.py' ";
  const Result drawn = swarmtune::test::shell(plot + "'" + dir("fit") + "'");
  ASSERT_EQ(drawn.status, 0) << drawn.output;
  EXPECT_GT(fs::file_size(dir_ / "fit" / "calibration.png"), 1000u);
  { std::ofstream(dir_ / "split" / "points.jsonl", std::ios::app) << "{not json\n"; }
  const Result broken = swarmtune::test::shell(plot + "'" + dir("split") + "'");
  EXPECT_EQ(broken.status, 2);
  EXPECT_THAT(broken.output, HasSubstr("points.jsonl: line 17: not JSON"));
  EXPECT_FALSE(fs::exists(dir_ / "split" / "calibration.png"));
}

TEST_F(FitSim, ScorePrintsOneLinePerRhoOnTheConfirmationTrials) {
  const Result r = run("fit-sim --quick --score --threads 1 --rho 600,1e4 --set count_range=0.02");
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] == '{') lines.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(lines.size(), 2u) << r.output;
  EXPECT_EQ(lines[0]["rho"], 600.0);
  EXPECT_EQ(lines[1]["rho"], 1e4);
  EXPECT_EQ(lines[0]["count_range"], 0.02);
  EXPECT_EQ(lines[0]["terms"].size(), 10u);
  EXPECT_EQ(run("fit-sim --quick --score").status, 2);
  const Result bad = run("fit-sim --quick --score --rho 600 --set wheel_colour=3");
  EXPECT_EQ(bad.status, 2);
  EXPECT_THAT(bad.output, HasSubstr("'wheel_colour' is not a scenario setting"));
}

TEST_F(FitSim, ABadRunFileIsOneLineNamingTheFileAndTheKey) {
  const fs::path bad = dir_ / "bad.toml";
  std::ofstream(bad) << "capacity10_scenario = \"nowhere.toml\"\n";
  const Result r = run("fit-sim --config '" + bad.string() + "' --out '" + dir("x") + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.output, HasSubstr("nowhere.toml"));
  const Result threads = run("fit-sim --quick --threads -3 --out '" + dir("y") + "'");
  EXPECT_EQ(threads.status, 2);
  EXPECT_THAT(threads.output, HasSubstr("--threads = -3"));
}

}  // namespace
