// The paper's experiments as a library (experiments/paper/), tested without the command line.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "experiments/paper/point_trials.h"
#include "experiments/paper/runs.h"
#include "sim/io.h"

namespace swarmtune::paper {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("swarmtune_paper_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

fs::path write(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

Context context_for(const fs::path& run_file, bool quick = false) {
  return Context{.name = "test",
                 .quick = quick,
                 .out = run_file.parent_path(),
                 .threads = 1,
                 .seed = 9,
                 .sets = {{"paper", 1.0, 600.0, {}, {}, {}}},
                 .params_from = {},
                 .command = "swarmtune experiment test",
                 .settings = Settings(run_file, quick)};
}

TEST(PaperRegistry, EveryShippedRunFileHasAnExperimentAndEveryExperimentARunFile) {
  std::set<std::string> files;
  for (const auto& entry : fs::directory_iterator(fs::path(SWARMTUNE_SOURCE_DIR) / "experiments" / "runs"))
    if (entry.path().extension() == ".toml") files.insert(entry.path().stem().string());
  EXPECT_EQ(files.erase("fit-sim"), 1u) << "the calibration's run file (swarmtune fit-sim), not an experiment";
  std::set<std::string> names;
  for (const Experiment& e : experiments()) {
    EXPECT_TRUE(names.insert(e.name).second) << "two experiments named " << e.name;
    EXPECT_NE(e.run, nullptr) << e.name;
    EXPECT_FALSE(e.what.empty()) << e.name;
    EXPECT_EQ(find_experiment(e.name), &e);
  }
  EXPECT_EQ(names, files);
  EXPECT_EQ(find_experiment("fig4"), nullptr);
}

TEST(PaperAnalysis, TheChoiceIsTheResourceWithTheMostRobotsAndATieChoosesNeither) {
  const std::vector<double> target_wins = {3600.0, 2.0, 7.0, 1.0};  // time, then resources 0, 1, 2
  EXPECT_EQ(chosen_at_end(target_wins, 3), 1);
  const std::vector<double> tie = {3600.0, 5.0, 5.0, 0.0};
  EXPECT_EQ(chosen_at_end(tie, 3), -1);
  const std::vector<double> nobody = {3600.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(chosen_at_end(nobody, 3), -1);
  // Only the first `resources` counts take part: the 9 robots of column 3 are outside.
  const std::vector<double> outside = {3600.0, 1.0, 0.0, 9.0};
  EXPECT_EQ(chosen_at_end(outside, 2), 0);
}

TEST(PaperAnalysis, ListsInOneCellRoundTripIncludingNonFiniteValues) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> values = {0.1, 1896.0, -2.5e-7, inf};
  const std::string text = join_values(values);
  EXPECT_EQ(text, "0.1;1896;-2.5e-07;inf");
  EXPECT_EQ(split_values(text), values);
  const std::vector<double> with_nan = split_values(join_values({std::nan(""), 3.0}));
  ASSERT_EQ(with_nan.size(), 2u);
  EXPECT_TRUE(std::isnan(with_nan[0]));
  EXPECT_EQ(with_nan[1], 3.0);
  EXPECT_TRUE(split_values("").empty());
}

TEST(PaperSettings, QuickOverlaysItsTableAndAMissingKeyNamesTheFileAndKey) {
  const fs::path dir = scratch("settings");
  const fs::path file = write(dir / "run.toml", "trials = 35\nscenario = 'a.toml'\n[quick]\ntrials = 4\n");
  EXPECT_EQ(Settings(file, false).integer("trials"), 35);
  EXPECT_EQ(Settings(file, true).integer("trials"), 4);
  EXPECT_EQ(Settings(file, false).path("scenario"), dir / "a.toml");  // relative to the run file
  try {
    Settings(file, false).number("duration");
    FAIL() << "a missing key must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(file.string()));
    EXPECT_THAT(e.what(), HasSubstr("'duration'"));
  }
  const fs::path no_quick = write(dir / "plain.toml", "trials = 35\n");
  EXPECT_THROW(Settings(no_quick, true), std::invalid_argument);
}

TEST(PaperPointTable, RowsAreReusedOnlyWhenMadeTheSameWay) {
  const fs::path dir = scratch("table");
  const fs::path run_file = write(dir / "run.toml", "trials = 35\n[quick]\ntrials = 4\n");
  const fs::path csv = dir / "points.csv";
  const Context full = context_for(run_file);
  {
    PointTable table(csv, {"set", "ratio", "share"}, 2, provenance(full));
    table.add({"paper", "1.3", "0.8"});
  }
  PointTable again(csv, {"set", "ratio", "share"}, 2, provenance(full));
  ASSERT_NE(again.find({"paper", "1.3"}), nullptr);
  EXPECT_EQ((*again.find({"paper", "1.3"}))[2], "0.8");
  EXPECT_EQ(again.find({"paper", "1.5"}), nullptr);

  const Context quick = context_for(run_file, true);  // other settings: its rows must not mix in
  try {
    PointTable mixed(csv, {"set", "ratio", "share"}, 2, provenance(quick));
    FAIL() << "a table made with other settings must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr(csv.string()));
    EXPECT_THAT(e.what(), HasSubstr("trials"));
  }
}

// A table the next run cannot trust is kept aside as PATH.damaged, never silently
// discarded and overwritten; rows are checked cell by cell, counts against their trials.
const std::vector<std::string> kChoiceColumns = {"set",  "ratio", "trials",  "target",       "other",
                                                 "ties", "share", "p_value", "discriminates"};

TEST(PaperPointTable, ADamagedHeaderKeepsTheFileAsideAndStartsAfresh) {
  const fs::path dir = scratch("damaged_header");
  const Context full = context_for(write(dir / "run.toml", "trials = 12\n"));
  const fs::path csv = dir / "points.csv";
  {
    PointTable table(csv, kChoiceColumns, 2, provenance(full));
    table.add({"paper", "1.3", "12", "7", "4", "1", "0.58", "0.5", "0"});
  }
  std::string text;
  {
    std::ifstream in(csv);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::string damaged = text;
  damaged[3] = 'X';  // "setX"... one byte of the header
  write(csv, damaged);
  testing::internal::CaptureStderr();
  PointTable again(csv, kChoiceColumns, 2, provenance(full));
  const std::string said = testing::internal::GetCapturedStderr();
  EXPECT_EQ(again.find({"paper", "1.3"}), nullptr);
  EXPECT_THAT(said, HasSubstr(csv.string() + ": its header is not this version's columns"));
  EXPECT_THAT(said, HasSubstr(csv.string() + ".damaged"));
  std::ifstream kept(csv.string() + ".damaged");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(kept), {}), damaged);
  // A second damaged copy never overwrites the first.
  again.add({"paper", "1.5", "12", "7", "4", "1", "0.58", "0.5", "0"});
  write(csv, damaged);
  testing::internal::CaptureStderr();
  PointTable third(csv, kChoiceColumns, 2, provenance(full));
  EXPECT_THAT(testing::internal::GetCapturedStderr(), HasSubstr(csv.string() + ".damaged.2"));
}

TEST(PaperPointTable, RowsThatCannotBeTrustedAreRunAgainAndTheFileKeptAside) {
  const fs::path dir = scratch("damaged_rows");
  const Context full = context_for(write(dir / "run.toml", "trials = 12\n"));
  const fs::path csv = dir / "points.csv";
  {
    PointTable table(csv, kChoiceColumns, 2, provenance(full));
    table.add({"paper", "1.3", "12", "7", "4", "1", "0.58", "0.5", "0"});
  }
  const std::string header = "set,ratio,trials,target,other,ties,share,p_value,discriminates\n";
  const std::string good = "paper,1.3,12,7,4,1,0.58,0.5,0\n";
  for (const auto& [row, why] : std::vector<std::pair<std::string, std::string>>{
           {"paper,1.5,12,7,4,1,0.58,0.5\n", "8 fields for 9 columns"},
           {"paper,1.5,12,0,13,0,0,0.5,0\n", "target + other + ties = 0 + 13 + 0: must add up to trials = 12"},
           {"paper,1.5,12,7x,4,1,0.58,0.5,0\n", "column 4 (target) = '7x': must be a whole number"},
           {"paper,1.5,12,7,4,1,0.58abc,0.5,0\n", "column 7 (share) = '0.58abc': must be a number"},
           {"paper,1.5,12,7,4,1,0.58,1.5,0\n", "column 8 (p_value) = '1.5': must be in [0, 1]"},
           {"paper,1.5,12,7,4,1,0.58,0.5,yes\n", "column 9 (discriminates) = 'yes': must be 0 or 1"},
           {"pa,per,1.5,12,7,4,1,0.58,0.5,0\n", "10 fields"}}) {
    write(csv, header + good + row);
    testing::internal::CaptureStderr();
    PointTable again(csv, kChoiceColumns, 2, provenance(full));
    const std::string said = testing::internal::GetCapturedStderr();
    EXPECT_NE(again.find({"paper", "1.3"}), nullptr) << row;  // the good row is reused
    EXPECT_EQ(again.find({"paper", "1.5"}), nullptr) << row;  // the bad one is run again
    EXPECT_THAT(said, HasSubstr("1 of its rows cannot be trusted (first at line 3: " + why)) << row;
    EXPECT_THAT(said, HasSubstr(".damaged")) << row;
    fs::remove(csv.string() + ".damaged");
  }
  // Lists hold one time per trial.
  const std::vector<std::string> times = {"set", "trials", "reached", "censored", "median_s", "times_s"};
  const fs::path tcsv = dir / "times.csv";
  {
    PointTable table(tcsv, times, 2, provenance(full));
    table.add({"paper", "3", "2", "1", "5", "4;5;inf"});
  }
  write(tcsv, "set,trials,reached,censored,median_s,times_s\npaper,3,2,1,5,4;5;inf\npaper,4,2,2,5,4;5;inf\n");
  testing::internal::CaptureStderr();
  PointTable again(tcsv, times, 2, provenance(full));
  EXPECT_THAT(testing::internal::GetCapturedStderr(), HasSubstr("3 times listed: must be one per trial (4)"));
  EXPECT_NE(again.find({"paper", "3"}), nullptr);
}

// The committed tables read back whole under the columns the experiments write, and a row
// read back is a fixed point of writing it out again (what the table fuzzer checks at random).
TEST(PaperPointTable, TheCommittedTablesReadBackWholeUnderTheirColumns) {
  const fs::path results = fs::path(SWARMTUNE_SOURCE_DIR) / "results";
  for (const auto& [file, columns] : std::vector<std::pair<std::string, const std::vector<std::string>*>>{
           {"fig4c/fig4c_inset.csv", &choice_columns()},
           {"fig4c/fig4c_main.csv", &choice_columns()},
           {"fig4d/fig4d.csv", &time_columns()},
           {"fig5c/fig5c.csv", &time_columns()},
           {"calibrated-figures/fig4d/fig4d.csv", &time_columns()}}) {
    const std::string text = sim::read_file((results / file).string());
    const PointRows read = parse_point_rows(text, *columns);
    ASSERT_TRUE(read.header_matches) << file;
    EXPECT_EQ(read.bad, 0u) << file << ": " << read.first_bad;
    EXPECT_GT(read.rows.size(), 0u) << file;
    EXPECT_EQ(point_table_text(*columns, read.rows), text) << file;
  }
  const PointRows wrong = parse_point_rows(point_table_text(time_columns(), {}), choice_columns());
  EXPECT_FALSE(wrong.header_matches);
  const PointRows cut = parse_point_rows(
      "set,ratio,trials,target,other,ties,share,p_value,discriminates\n"
      "paper,1.3,12,7,4,1,0.58,0.5,0\npaper,1.5,12,0,13,0,0,0.5,0\n",
      kChoiceColumns);
  ASSERT_EQ(cut.rows.size(), 1u);
  EXPECT_EQ(cut.bad, 1u);
  EXPECT_THAT(cut.first_bad, HasSubstr("line 3: target + other + ties = 0 + 13 + 0"));
}

TEST(PaperSeeds, ATrialSeedDependsOnItsKeysNotOnItsPlaceInASweep) {
  const fs::path dir = scratch("seeds");
  const Context c = context_for(write(dir / "run.toml", "trials = 1\n"));
  EXPECT_EQ(trial_seed(c, {20, ratio_key(1.3), 4}), trial_seed(c, {20, ratio_key(1.3), 4}));
  EXPECT_NE(trial_seed(c, {20, ratio_key(1.3), 4}), trial_seed(c, {20, ratio_key(1.3), 5}));
  EXPECT_NE(trial_seed(c, {20, ratio_key(1.3), 4}), trial_seed(c, {20, ratio_key(1.31), 4}));
  EXPECT_EQ(ratio_key(1.3), 1300000u);
  Context other = c;
  other.seed = 10;
  EXPECT_NE(trial_seed(c, {20}), trial_seed(other, {20}));
}

TEST(PaperSummary, EverySummaryOpensWithWhatRegeneratesIt) {
  const fs::path dir = scratch("summary");
  const Context c = context_for(write(dir / "run.toml", "trials = 3\n"));
  const nlohmann::json s = common_summary(c);
  EXPECT_EQ(s["command"], "swarmtune experiment test");
  EXPECT_EQ(s["seed"], 9);
  EXPECT_EQ(s["settings"]["trials"], 3);
  ASSERT_EQ(s["parameter_sets"].size(), 1u);
  EXPECT_EQ(s["parameter_sets"][0]["rho"], 600.0);
}

// A figure point's trials rebuilt from their text (what an MPI worker does) are the same
// trials: every outcome's numbers equal the ones run here, on any thread count.
TEST(PointTrials, ItsTextRebuildsTheSameTrials) {
  sim::Scenario scenario = sim::figure4a_scenario();
  scenario.duration = 900.0;
  const int target = scenario.target_index(), other = 1 - target;
  for (const Outcome outcome : {Outcome::chosen, Outcome::decision_time, Outcome::adaptation_time}) {
    PointTrials point{scenario, 77, 6, outcome, target, other, outcome == Outcome::adaptation_time ? 100.0 : 0.0};
    if (outcome == Outcome::adaptation_time) {
      point.scenario.resources[static_cast<std::size_t>(target)].appears_at = 100.0;
      point.scenario.duration = 3600.0;
    }
    std::vector<double> here;
    for (std::size_t i = 0; i < 6; ++i) here.push_back(run_trial(point, i));
    Progress progress("test", "point", 6);
    EXPECT_EQ(run_point(point, 2, nullptr, progress), here);
    const std::unique_ptr<fitness::Jobs> jobs = point_trial_jobs(point_trials_text(point));
    ASSERT_EQ(jobs->jobs(), 6u);
    std::vector<fitness::JobResult> rebuilt(4);
    jobs->run_range(2, rebuilt, 1, {});
    for (std::size_t k = 0; k < rebuilt.size(); ++k) {
      EXPECT_EQ(rebuilt[k].error, "");
      EXPECT_EQ(rebuilt[k].value, here[2 + k]) << static_cast<int>(outcome) << " trial " << 2 + k;
    }
    // Different trials differ somewhere (the seeds reach the runs).
    EXPECT_GT(std::set<double>(here.begin(), here.end()).size(), 1u) << static_cast<int>(outcome);
  }
}

TEST(PointTrials, ADamagedTextIsRefusedNamingTheField) {
  const PointTrials point{sim::figure4a_scenario(), 1, 3, Outcome::chosen, 0, 1, 0.0};
  const std::string good = point_trials_text(point);
  const auto refused = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    try {
      (void)parse_point_trials(text, "the point");
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(refused("\"outcome\":\"chosen\"", "\"outcome\":\"mode\""), HasSubstr("the point: outcome = 'mode'"));
  EXPECT_THAT(refused("\"other\":1", "\"other\":7"), HasSubstr("other = 7: must be a resource index in [0, 2)"));
  EXPECT_THAT(refused("\"trials\":3", "\"trials\":-3"), HasSubstr("trials = -3"));
  EXPECT_THAT(refused("\"seed\":1", "\"seeds\":1"), HasSubstr("no 'seed'"));
  EXPECT_THAT(refused("{", "["), HasSubstr("not a JSON object"));
}

// A shard file's numbers must be ones its point's trials could have reported: a decision time in
// [0, the run's duration] or inf (never), not a negative time, one past the run's end or 1e300.
TEST(TrialStore, AShardNumberItsPointCouldNotReportIsRefusedNamingTheLineAndTheValue) {
  const std::string text =
      sim::read_file((fs::path(SWARMTUNE_SOURCE_DIR) / "fuzz/corpus/shard/fig4d_shard.jsonl").string());
  const std::string first = text.substr(0, text.find('\n') + 1);
  const std::string value = "\"values\":[\"739\"]";
  ASSERT_NE(first.find(value), std::string::npos) << first.substr(first.size() - 80);
  TrialStore ok;
  EXPECT_NO_THROW(ok.read_shard(first, "shard.jsonl"));
  for (const char* bad : {"-5", "1e300", "900.5"}) {
    std::string line = first;
    line.replace(line.find(value), value.size(), std::string("\"values\":[\"") + bad + "\"]");
    TrialStore store;
    try {
      store.read_shard(line, "shard.jsonl");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(std::string("shard.jsonl: line 1: values[0] = '") + bad +
                                                 "': not a number this point's trials can report: a time in [0, 900]"))
          << e.what();
    }
  }
  std::string never = first;
  never.replace(never.find(value), value.size(), "\"values\":[\"inf\"]");
  TrialStore store;
  EXPECT_NO_THROW(store.read_shard(never, "shard.jsonl"));
}

}  // namespace
}  // namespace swarmtune::paper
