// SPDX-License-Identifier: GPL-3.0-or-later
// Batch studies: option parsing with one-line errors, the run order and shards, statistics against
// hand-computed values, and whole studies: independent of --jobs and sharding, failed runs as rows,
// resume, paired comparisons checked against the rows, success rates.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/sim_runner.hpp"
#include "morepucks/study/plan.hpp"
#include "morepucks/study/plots.hpp"
#include "morepucks/study/run_record.hpp"
#include "morepucks/study/study.hpp"
#include "morepucks/study/summary.hpp"

#include "support/test_support.hpp"

namespace morepucks::study {
namespace {

/// Splits one CSV line (RFC 4180 quoting), independently of the writer.
std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

TEST(StudySpec, SeedsSetsAndShardsParseOrSayWhatIsWrong) {
  EXPECT_EQ(parseSeeds("3"), (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ(parseSeeds("5-7"), (std::vector<std::uint64_t>{5, 6, 7}));
  MOREPUCKS_EXPECT_THROW_WITH(parseSeeds("7-5"), InvalidArgument, "--seeds 7-5: expected a non-empty range");
  MOREPUCKS_EXPECT_THROW_WITH(parseSeeds("x"), InvalidArgument, "--seeds x: expected A-B (inclusive) or N");
  const GridAxis a = parseSet("/defaults/controller/params/gain_1_s=[0.2, 0.5, 1]");
  EXPECT_EQ(a.pointer, "/defaults/controller/params/gain_1_s");
  EXPECT_EQ(a.values.size(), 3U);
  MOREPUCKS_EXPECT_THROW_WITH(parseSet("gain=[1]"), InvalidArgument, "--set gain=[1]: \"gain\" is not a JSON pointer");
  MOREPUCKS_EXPECT_THROW_WITH(parseSet("/a=1"), InvalidArgument, "must be a non-empty JSON array");
  MOREPUCKS_EXPECT_THROW_WITH(parseSet("/a=[1,"), InvalidArgument, "the values are not JSON");
  MOREPUCKS_EXPECT_THROW_WITH(checkAxis(parseSet("/duration_s/x=[1]"), nlohmann::json{{"duration_s", 5}}, "s.json"),
                              InvalidArgument,
                              "--set /duration_s/x: in s.json, \"/duration_s\" is a number, not an object");
  EXPECT_EQ(parseShard("2/5"), (std::pair<int, int>{2, 5}));
  MOREPUCKS_EXPECT_THROW_WITH(parseShard("6/5"), InvalidArgument, "--shard 6/5: expected K/N");
  // The largest seeds end (fuzz_options found the loop that did not).
  EXPECT_EQ(parseSeeds("18446744073709551614-18446744073709551615"),
            (std::vector<std::uint64_t>{18446744073709551614ULL, 18446744073709551615ULL}));
  // Into a list only at an element it has: a new index would grow the list with nulls.
  const nlohmann::json two_robots{{"robots", {{{"id", 1}}, {{"id", 2}}}}};
  checkAxis(parseSet("/robots/1/id=[3]"), two_robots, "s.json");
  checkAxis(parseSet("/robots/1=[{}]"), two_robots, "s.json");
  MOREPUCKS_EXPECT_THROW_WITH(checkAxis(parseSet("/robots/99999999/x=[1]"), two_robots, "s.json"), InvalidArgument,
                              "in s.json, the list \"/robots\" has no element \"99999999\" (it has 2)");
  MOREPUCKS_EXPECT_THROW_WITH(checkAxis(parseSet("/robots/-=[1]"), two_robots, "s.json"), InvalidArgument,
                              "has no element \"-\"");
  MOREPUCKS_EXPECT_THROW_WITH(checkAxis(parseSet("/defaults/ots/99999999/x=[1]"), two_robots, "s.json"),
                              InvalidArgument, "in s.json, \"ots\" does not exist and would be made a list");
  MOREPUCKS_EXPECT_THROW_WITH(checkAxis(parseSet("/robots//x=[1]"), two_robots, "s.json"), InvalidArgument,
                              "in s.json, the pointer cannot be followed");
}

TEST(StudySpec, ShardsPartitionTheRunsAndPairsStayAdjacent) {
  const auto runs = enumerateRuns({parseSet("/a=[1,2,3]"), parseSet("/b=[true,false]")}, parseSeeds("4"), 2);
  ASSERT_EQ(runs.size(), 3U * 2U * 4U * 2U);
  EXPECT_EQ(runs[0].seed, runs[1].seed);
  EXPECT_EQ(runs[1].scenario, 1) << "the pair of a seed is adjacent";
  std::set<std::size_t> seen;
  for (int k = 1; k <= 3; ++k) {
    for (const auto& r : shardOf(runs, {k, 3})) {
      EXPECT_TRUE(seen.insert(r.index).second) << "run " << r.index << " in two shards";
    }
  }
  EXPECT_EQ(seen.size(), runs.size());
}

TEST(StudyStatistics, DescribeMatchesHandComputedValues) {
  const Stats s = describe({4.0, 1.0, 3.0, 2.0});
  EXPECT_EQ(s.n, 4U);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(*s.std, std::sqrt(5.0 / 3.0));
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.p5, 1.15);   // position 0.15 between 1 and 2
  EXPECT_DOUBLE_EQ(s.p95, 3.85);  // position 2.85 between 3 and 4
  EXPECT_FALSE(describe({7.0}).std.has_value());
}

const char* kScenario = R"({"name": "tiny", "duration_s": 2, "control_period_s": 0.1, "log_period_s": 0.5,
  "channel": {"sensing_range_m": 0.8},
  "defaults": {"model": {"type": "single_integrator"}, "controller": {"name": "consensus_rendezvous"}},
  "random_start": {"count": 4, "min_separation_m": 0.15, "region_m": [0.6, 0.4, 1.4, 1.1], "require_connected": true},
  "success": {"metric": "final_spread_m", "op": "<", "value": 0.3}})";

std::string writeScenario(const morepucks::test::TempDir& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir.file(name)) << text;
  return dir.file(name);
}

/// runs.csv without the columns that time the runs (they are allowed to differ).
std::string withoutTiming(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    rows.push_back(splitCsv(line));
  }
  std::set<std::size_t> drop;
  for (std::size_t c = 0; c < rows[0].size(); ++c) {
    if (rows[0][c] == "wall_time_s" || rows[0][c] == "real_time_factor") {
      drop.insert(c);
    }
  }
  std::string out;
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size(); ++c) {
      if (drop.count(c) == 0) {
        out += r[c] + ",";
      }
    }
    out += "\n";
  }
  return out;
}

StudyOptions options(const std::string& scenario, const std::string& out) {
  StudyOptions o;
  o.scenario_path = scenario;
  o.seeds = parseSeeds("1-4");
  o.grid = {parseSet("/defaults/controller/params/gain_1_s=[0.5, 2.0]")};
  o.out_dir = out;
  o.progress = false;
  return o;
}

TEST(Study, ResultsDoNotDependOnJobsOrShardsAndMergeGivesTheSameTables) {
  morepucks::test::TempDir dir;
  const std::string scenario = writeScenario(dir, "s.json", kScenario);
  StudyOptions one = options(scenario, dir.file("one"));
  one.jobs = 1;
  const StudyOutcome r1 = runStudy(one);
  EXPECT_EQ(r1.runs, 8U);
  EXPECT_EQ(r1.done, 8U);
  EXPECT_EQ(r1.failed, 0U);
  StudyOptions two = options(scenario, dir.file("two"));
  two.jobs = 2;
  runStudy(two);
  const std::string csv = withoutTiming(morepucks::test::readFile(dir.file("one/runs.csv")));
  EXPECT_EQ(withoutTiming(morepucks::test::readFile(dir.file("two/runs.csv"))), csv);
  for (int k = 1; k <= 3; ++k) {
    StudyOptions s = options(scenario, dir.file("shard" + std::to_string(k)));
    s.shard = {k, 3};
    s.jobs = 2;
    runStudy(s);
  }
  mergeStudies({dir.file("shard1"), dir.file("shard2"), dir.file("shard3")}, dir.file("merged"));
  EXPECT_EQ(withoutTiming(morepucks::test::readFile(dir.file("merged/runs.csv"))), csv);
  auto a = nlohmann::json::parse(morepucks::test::readFile(dir.file("one/summary.json")));
  auto b = nlohmann::json::parse(morepucks::test::readFile(dir.file("merged/summary.json")));
  for (auto* j : {&a, &b}) {
    for (auto& p : (*j)["points"]) {
      p["metrics"].erase("wall_time_s");
      p["metrics"].erase("real_time_factor");
    }
  }
  EXPECT_EQ(a, b);
  EXPECT_NE(csv.find("gain_1_s"), std::string::npos) << "a column per grid pointer";
  MOREPUCKS_EXPECT_THROW_WITH(mergeStudies({dir.file("shard1"), dir.file("shard1")}, dir.file("m2")), InvalidArgument,
                              "is in two folders");
}

TEST(Study, RowsReadBackAsTheRunsMetricsAndSuccessIsJudged) {
  morepucks::test::TempDir dir;
  StudyOptions o = options(writeScenario(dir, "s.json", kScenario), dir.file("out"));
  o.keep_runs = true;
  o.grid.clear();
  o.seeds = parseSeeds("2");
  runStudy(o);
  std::istringstream in(morepucks::test::readFile(dir.file("out/runs.csv")));
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  const auto h = splitCsv(header);
  const auto v = splitCsv(row);
  const auto m = nlohmann::json::parse(morepucks::test::readFile(dir.file("out/runs/0/metrics.json")));
  for (const char* key : {"final_spread_m", "min_inter_robot_distance_m", "messages.sent", "steps"}) {
    const auto at = std::find(h.begin(), h.end(), key) - h.begin();
    ASSERT_LT(static_cast<std::size_t>(at), h.size()) << key;
    const std::string dotted(key);
    const double expected =
        dotted == "messages.sent" ? m.at("messages").at("sent").get<double>() : m.at(key).get<double>();
    EXPECT_EQ(std::stod(v[static_cast<std::size_t>(at)]), expected) << key << " reads back exactly";
  }
  const auto success = std::find(h.begin(), h.end(), "success") - h.begin();
  EXPECT_EQ(v[static_cast<std::size_t>(success)], m.at("final_spread_m").get<double>() < 0.3 ? "1" : "0");
  const auto summary = nlohmann::json::parse(morepucks::test::readFile(dir.file("out/summary.json")));
  EXPECT_FALSE(summary.at("points")[0].at("success_rate").is_null());
}

TEST(Study, EachRunsScenarioJsonIsThePointAndSeedItRanAndReproducesIt) {
  // A study changes a scenario only by its grid point and seed, both applied to the document before
  // it is parsed: the run folder's scenario.json is what ran, and running it again gives the same run.
  morepucks::test::TempDir dir;
  StudyOptions o = options(writeScenario(dir, "s.json", kScenario), dir.file("out"));
  o.keep_runs = true;
  o.seeds = parseSeeds("7-7");
  runStudy(o);
  std::set<double> gains;
  for (const char* run : {"0", "1"}) {
    const std::string folder = dir.file(std::string("out/runs/") + run);
    const auto recorded = nlohmann::json::parse(morepucks::test::readFile(folder + "/scenario.json"));
    EXPECT_EQ(recorded.at("seed").get<int>(), 7) << run;
    gains.insert(recorded.at("defaults").at("controller").at("params").at("gain_1_s").get<double>());
    const auto metrics = nlohmann::json::parse(morepucks::test::readFile(folder + "/metrics.json"));
    sim::SimulationOptions again;
    again.out_dir = dir.file(std::string("again") + run);
    again.progress = false;
    again.console_log = false;
    again.plot = false;
    sim::runSimulation(sim::loadScenario(folder + "/scenario.json"), again);
    const auto metrics_again = nlohmann::json::parse(morepucks::test::readFile(again.out_dir + "/metrics.json"));
    EXPECT_EQ(metrics_again.at("final_spread_m"), metrics.at("final_spread_m")) << run;
    EXPECT_EQ(metrics_again.at("steps"), metrics.at("steps")) << run;
  }
  EXPECT_EQ(gains, (std::set<double>{0.5, 2.0})) << "each run records its own grid point";
}

TEST(Study, AFailedRunIsARowAndResumeSkipsFinishedRuns) {
  morepucks::test::TempDir dir;
  StudyOptions o = options(writeScenario(dir, "s.json", kScenario), dir.file("out"));
  o.grid = {parseSet("/duration_s=[1, -5]")};
  o.seeds = parseSeeds("2");
  const StudyOutcome r = runStudy(o);
  EXPECT_EQ(r.done, 4U);
  EXPECT_EQ(r.failed, 2U);
  const std::string csv = morepucks::test::readFile(dir.file("out/runs.csv"));
  EXPECT_NE(csv.find("failed"), std::string::npos);
  EXPECT_NE(csv.find("/duration_s: expected a number in"), std::string::npos) << csv;
  MOREPUCKS_EXPECT_THROW_WITH(runStudy(o), InvalidArgument, "already holds a study; give --resume");
  // Lose the last finished run (as if the study had been killed), then resume: only it runs again.
  std::string lines = morepucks::test::readFile(dir.file("out/runs.jsonl"));
  lines.erase(lines.rfind('\n', lines.size() - 2) + 1);
  std::ofstream(dir.file("out/runs.jsonl"), std::ios::trunc) << lines;
  MOREPUCKS_EXPECT_THROW_WITH(
      [&] {
        StudyOptions typo = o;
        typo.out_dir = dir.file("typo");
        typo.grid = {parseSet("/defaults/controler/name=[\"stop\"]")};
        runStudy(typo);
      }(),
      InvalidArgument, "--set /defaults/controler/name:");
  o.resume = true;
  const StudyOutcome again = runStudy(o);
  EXPECT_EQ(again.skipped, 3U);
  EXPECT_EQ(again.done, 1U);
  EXPECT_EQ(morepucks::test::readFile(dir.file("out/runs.csv")), csv) << "the same table as the first time";
  o.seeds = parseSeeds("3");
  MOREPUCKS_EXPECT_THROW_WITH(runStudy(o), InvalidArgument, "holds another study");
}

TEST(Study, PairedComparisonsAreTheDifferencesOfThePairedRows) {
  morepucks::test::TempDir dir;
  std::string faster = kScenario;
  faster.replace(faster.find("\"name\": \"tiny\""), 14, "\"name\": \"fast\"");
  faster.replace(faster.find("\"consensus_rendezvous\"}"), 23,
                 "\"consensus_rendezvous\", \"params\": {\"gain_1_s\": 3.0}}");
  StudyOptions o = options(writeScenario(dir, "a.json", kScenario), dir.file("out"));
  o.compare_path = writeScenario(dir, "b.json", faster);
  o.grid.clear();
  runStudy(o);
  const auto records = readRecords(dir.file("out/runs.jsonl"));
  ASSERT_EQ(records.size(), 8U);
  std::vector<double> diff;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    double a = 0, b = 0;
    for (const auto& r : records) {
      if (r.spec.seed == seed) {
        (r.spec.scenario == 0 ? a : b) = *r.metrics.at("final_spread_m");
      }
    }
    diff.push_back(b - a);
  }
  const auto summary = nlohmann::json::parse(morepucks::test::readFile(dir.file("out/summary.json")));
  const auto& d = summary.at("comparison")[0].at("metrics").at("final_spread_m");
  EXPECT_EQ(d.at("pairs").get<int>(), 4);
  EXPECT_NEAR(d.at("difference").at("mean").get<double>(), (diff[0] + diff[1] + diff[2] + diff[3]) / 4.0, 1e-15);
  EXPECT_NE(d.at("difference").at("mean").get<double>(), 0.0) << "the gain changes the outcome";
  EXPECT_NE(morepucks::test::readFile(dir.file("out/summary.md")).find("Paired comparison"), std::string::npos);
}

TEST(StudySuccess, ACriterionJudgesDottedNumbersAndBooleansAndFailsOnNull) {
  const nlohmann::json m = {{"final_spread_m", 0.1},
                            {"stop_condition_met", true},
                            {"disconnected_at_s", nullptr},
                            {"diagnostics", {{"err_m", {{"final", 0.02}}}}}};
  EXPECT_TRUE((sim::SuccessCriterion{"final_spread_m", "<", 0.2}.met(m)));
  EXPECT_FALSE((sim::SuccessCriterion{"final_spread_m", ">=", 0.2}.met(m)));
  EXPECT_TRUE((sim::SuccessCriterion{"stop_condition_met", ">=", 1}.met(m)));
  EXPECT_TRUE((sim::SuccessCriterion{"diagnostics.err_m.final", "<=", 0.02}.met(m)));
  EXPECT_FALSE((sim::SuccessCriterion{"disconnected_at_s", "<", 1e9}.met(m))) << "null: never happened";
  EXPECT_FALSE((sim::SuccessCriterion{"no.such.key", "<", 1e9}.met(m)));
  MOREPUCKS_EXPECT_THROW_WITH(sim::parseScenario(R"({"defaults": {"controller": {"name": "stop"}},
      "robots": [{"id": 1, "pose": [1, 1, 0]}], "success": {"metric": "x", "op": "<>", "value": 1}})",
                                                 "t.json"),
                              ConfigError, "t.json: /success/op: expected one of");
}

TEST(StudyPlan, APlanRunsItsStudiesWritesOneReportAndResumes) {
  morepucks::test::TempDir dir;
  writeScenario(dir, "s.json", kScenario);
  writeScenario(dir, "plan.json", R"({"title": "Tiny results", "studies": [
      {"name": "tiny", "title": "Tiny rendezvous", "text": "What it shows.", "scenario": "s.json", "seeds": "3",
       "grid": {"/defaults/controller/params/gain_1_s": [0.5, 2.0]}, "metrics": ["final_spread_m", "disconnected_at_s"], "series": ["neighbours"]}]})");
  const Plan plan = loadPlan(dir.file("plan.json"));
  ASSERT_EQ(plan.studies.size(), 1U);
  PlanOptions o;
  o.out_dir = dir.file("out");
  o.command = "morepucks-cli study --plan plan.json --out out";
  o.progress = false;
  ASSERT_TRUE(runPlan(plan, o));
  const std::string report = morepucks::test::readFile(dir.file("out/report.md"));
  EXPECT_EQ(report.rfind("# Tiny results\n\nGenerated by `morepucks-cli study --plan plan.json --out out` on ", 0), 0U)
      << report;
  EXPECT_NE(report.find("## Tiny rendezvous"), std::string::npos);
  EXPECT_NE(report.find("`/defaults/controller/params/gain_1_s` = 2.0 | 3 | 0 | 100 % | `final_spread_m`"),
            std::string::npos)
      << report;
  EXPECT_NE(report.find("`disconnected_at_s` | null in every run"), std::string::npos) << report;
  EXPECT_NE(report.find("![dist/final_spread_m.png](report/tiny/dist/final_spread_m.png)"), std::string::npos)
      << report;
  EXPECT_NE(report.find("](report/tiny/vs/gain_1_s/final_spread_m.png)"), std::string::npos) << report;
  EXPECT_NE(report.find("](report/tiny/time/neighbours-p1.png)"), std::string::npos) << report;
  EXPECT_TRUE(std::filesystem::exists(dir.file("out/report/tiny/time/neighbours-p1.png")))
      << "copied beside the report";
  const std::string csv = morepucks::test::readFile(dir.file("out/tiny/runs.csv"));
  ASSERT_TRUE(runPlan(plan, o)) << "a second run resumes: nothing to do";
  EXPECT_EQ(morepucks::test::readFile(dir.file("out/tiny/runs.csv")), csv);
}

TEST(StudyPlan, ABadPlanIsAOneLineErrorNamingTheField) {
  morepucks::test::TempDir dir;
  writeScenario(dir, "s.json", kScenario);
  writeScenario(dir, "a.json", R"({"studies": [{"name": "x", "scenario": "nope.json", "metrics": ["a"]}]})");
  MOREPUCKS_EXPECT_THROW_WITH(loadPlan(dir.file("a.json")), ConfigError, "a.json: /studies/0/scenario: no such file");
  writeScenario(dir, "b.json",
                R"({"studies": [{"name": "x", "scenario": "s.json", "seeds": "9-1", "metrics": ["a"]}]})");
  MOREPUCKS_EXPECT_THROW_WITH(loadPlan(dir.file("b.json")), ConfigError, "b.json: /studies/0/seeds: --seeds 9-1");
  writeScenario(dir, "c.json", R"({"studies": [{"name": "x", "scenario": "s.json", "metrics": ["a"]},
      {"name": "x", "scenario": "s.json", "metrics": ["a"]}]})");
  MOREPUCKS_EXPECT_THROW_WITH(loadPlan(dir.file("c.json")), ConfigError,
                              "c.json: /studies/1/name: study name \"x\" is used twice");
}

TEST(StudyPlots, RunSeriesAreTheMeanOverRobotsAndEveryKindOfPlotIsWritten) {
  morepucks::test::TempDir dir;
  std::ofstream(dir.file("d.csv"))
      << "t,robot,name,value\n0.0000,1,err_m,1.0\n0.0000,2,err_m,3.0\n0.0000,,lambda2_true,0.5\n"
         "0.1000,1,err_m,0.5\n0.1000,2,err_m,nan\n";
  writeRunSeries(dir.file("d.csv"), dir.file("s.csv"));
  EXPECT_EQ(morepucks::test::readFile(dir.file("s.csv")),
            "t,name,value\n0,err_m,2\n0,lambda2_true,0.5\n0.1,err_m,0.5\n")
      << "per tick the mean over the robots that reported a finite value";
  StudyOptions o = options(writeScenario(dir, "s.json", kScenario), dir.file("out"));
  o.seeds = parseSeeds("3");
  runStudy(o);
  namespace fs = std::filesystem;
  EXPECT_TRUE(fs::exists(dir.file("out/plots/dist/final_spread_m.png")));
  EXPECT_TRUE(fs::exists(dir.file("out/plots/vs/gain_1_s/final_spread_m.png"))) << "a metric against the grid axis";
  EXPECT_TRUE(fs::exists(dir.file("out/plots/time/neighbours-p1.png"))) << "a diagnostic over time, grid point 1";
  EXPECT_TRUE(fs::exists(dir.file("out/series/0.csv")));
}

}  // namespace
}  // namespace morepucks::study
