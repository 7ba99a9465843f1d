// SPDX-License-Identifier: GPL-3.0-or-later
// End-to-end tests of the morepucks-cli executable.
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace morepucks {
namespace {

std::string cli() {
  return test::binaryPath("morepucks-cli");
}

std::vector<std::string> lines(const std::string& text) {
  return test::splitLines(text);
}

TEST(Cli, HelpOnEverySubcommand) {
  for (const char* sub : {"", "controllers", "simulate", "bench", "bench sim", "study", "study merge"}) {
    const auto r = test::runCommand(cli() + " " + sub + " --help");
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub;
  }
}

TEST(Cli, ControllersJsonListsParameters) {
  const auto r = test::runCommand(cli() + " controllers --json 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0);
  const auto j = nlohmann::json::parse(r.output);
  bool found = false;
  for (const auto& c : j) {
    if (c.at("name") == "consensus_rendezvous") {
      found = true;
      EXPECT_EQ(c.at("params").at(0).at("name"), "gain_1_s");
      EXPECT_EQ(c.at("params").at(0).at("unit"), "1/s");
    }
  }
  EXPECT_TRUE(found);
}

TEST(Cli, SimulateWritesTrajectoryMetricsAndPlot) {
  test::TempDir dir;
  const auto r =
      test::runCommand(cli() + " simulate --scenario " + test::sourcePath("config/scenarios/rendezvous.json") +
                       " --out " + dir.file("run") + " --no-progress");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(dir.file("run") + "/trajectory.csv"), std::string::npos) << "says where the logs are";
  EXPECT_FALSE(std::filesystem::exists(dir.file("run/RUNNING"))) << "a run that ended removes its marker";
  const auto rows = lines(test::readFile(dir.file("run/trajectory.csv")));
  ASSERT_GT(rows.size(), 9U);
  EXPECT_EQ(rows[0].rfind("t,robot,x_m,y_m,theta_rad", 0), 0U);
  EXPECT_EQ(rows[1].rfind("0.0000,1,", 0), 0U);
  const auto m = nlohmann::json::parse(test::readFile(dir.file("run/metrics.json")));
  for (const char* key : {"duration_s", "steps", "wall_time_s", "min_inter_robot_distance_m", "final_spread_m"}) {
    EXPECT_TRUE(m.contains(key)) << key;
  }
  EXPECT_LT(m.at("final_spread_m").get<double>(), 0.12) << "the robots gathered";
  EXPECT_GE(m.at("min_inter_robot_distance_m").get<double>(), 0.069) << "bodies do not overlap";
  std::ifstream png(dir.file("run/trajectory.png"), std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_TRUE(std::ifstream(dir.file("run/scenario.json")).good());
  EXPECT_TRUE(std::ifstream(dir.file("run/log.txt")).good());
}

// simulate --scenario on an experiment: its robots in the simulator, one note of what is not used.
TEST(Cli, SimulateTakesAnExperiment) {
  test::TempDir dir;
  const auto r = test::runCommand(cli() + " simulate --no-progress --no-plot --duration 3 --seed 4 --scenario " +
                                  test::sourcePath("config/experiments/sim-formation.json") + " --out " +
                                  dir.file("run") + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("note: experiment \"sim-formation\" runs in the simulator"), std::string::npos) << r.output;
  const auto m = nlohmann::json::parse(test::readFile(dir.file("run/metrics.json")));
  EXPECT_EQ(m.at("scenario"), "sim-formation");
  EXPECT_EQ(m.at("seed"), 4);
  EXPECT_EQ(m.at("robots"), 8);
  EXPECT_DOUBLE_EQ(m.at("duration_s").get<double>(), 3.0);
  const auto again = test::runCommand(cli() + " simulate --no-progress --no-plot --scenario " +
                                      dir.file("run/scenario.json") + " --out " + dir.file("again") + " 2>&1");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(test::readFile(dir.file("again/trajectory.csv")).substr(0, 4000),
            test::readFile(dir.file("run/trajectory.csv")).substr(0, 4000))
      << "the recorded scenario.json (the experiment, seed 4) reproduces the run";
}

TEST(Cli, SameSeedGivesByteIdenticalTrajectories) {
  test::TempDir dir;
  const std::string scenario = test::sourcePath("config/scenarios/formation.json");
  for (const char* run : {"a", "b"}) {
    ASSERT_EQ(test::runCommand(cli() + " simulate --scenario " + scenario +
                               " --seed 5 --duration 5 --no-plot --no-progress --out " + dir.file(run))
                  .exit_code,
              0);
  }
  ASSERT_EQ(test::runCommand(cli() + " simulate --scenario " + scenario +
                             " --seed 6 --duration 5 --no-plot --no-progress --out " + dir.file("c"))
                .exit_code,
            0);
  const std::string a = test::readFile(dir.file("a/trajectory.csv"));
  EXPECT_EQ(a, test::readFile(dir.file("b/trajectory.csv")));
  EXPECT_NE(a, test::readFile(dir.file("c/trajectory.csv")));
}

TEST(Cli, BadInputGivesOneClearLineAndNonZeroExit) {
  test::TempDir dir;
  test::writeFile(dir.file("typo.json"), R"({"duration_s": 5, "robts": []})");
  const auto r = test::runCommand(cli() + " simulate --scenario " + dir.file("typo.json") + " --out " + dir.file("o"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(lines(r.output).size(), 1U) << r.output;
  EXPECT_NE(r.output.find("typo.json: /robts: unknown field \"robts\""), std::string::npos) << r.output;

  const auto missing = test::runCommand(cli() + " simulate --scenario /no/such.json");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("/no/such.json"), std::string::npos);

  // A second run into the same folder does not overwrite the first.
  ASSERT_EQ(
      test::runCommand(cli() + " simulate --duration 1 --no-plot --no-progress --out " + dir.file("same")).exit_code,
      0);
  const std::string first = test::readFile(dir.file("same/trajectory.csv"));
  const auto again =
      test::runCommand(cli() + " simulate --duration 2 --no-plot --no-progress --out " + dir.file("same"));
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("--force"), std::string::npos);
  EXPECT_EQ(test::readFile(dir.file("same/trajectory.csv")), first);
}

TEST(Cli, StudyRunsShardsMergesAndRefusesABadSetInOneLine) {
  test::TempDir dir;
  const std::string base = cli() + " study --no-progress --scenario " +
                           test::sourcePath("config/scenarios/formation.json") +
                           " --seeds 3 --set '/duration_s=[5,10]'";
  const auto whole = test::runCommand(base + " --jobs 2 --out " + dir.file("whole"));
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  EXPECT_NE(whole.output.find("6 runs: 6 done now"), std::string::npos) << whole.output;
  for (const char* k : {"1", "2"}) {
    const auto r = test::runCommand(base + " --shard " + k + "/2 --jobs 1 --out " + dir.file(std::string("s") + k));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  const auto merged =
      test::runCommand(cli() + " study merge " + dir.file("s1") + " " + dir.file("s2") + " --out " + dir.file("m"));
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  EXPECT_EQ(lines(test::readFile(dir.file("m/runs.csv"))).size(), 7U) << "a header and 6 rows";
  EXPECT_EQ(lines(test::readFile(dir.file("m/runs.csv")))[0], lines(test::readFile(dir.file("whole/runs.csv")))[0]);
  const auto bad = test::runCommand(cli() + " study --scenario " + test::sourcePath("config/scenarios/formation.json") +
                                    " --set '/defaults/controler/name=[\"stop\"]' --out " + dir.file("bad"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_EQ(lines(bad.output).size(), 1U) << bad.output;
  EXPECT_NE(bad.output.find("--set /defaults/controler/name:"), std::string::npos) << bad.output;
}

/// Every line of a CSV but the last (which a kill may cut) has `commas` commas.
void expectWholeLines(const std::string& path, std::size_t commas, const std::string& when) {
  const auto rows = lines(test::readFile(path));
  ASSERT_GE(rows.size(), 1U) << path << " " << when;
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
    ASSERT_EQ(static_cast<std::size_t>(std::count(rows[i].begin(), rows[i].end(), ',')), commas)
        << path << " line " << i + 1 << " " << when << ": " << rows[i];
  }
}

TEST(Cli, SigkillAtAnyInstantLeavesReadableLogsAndAMarkedFolder) {
  test::TempDir dir;
  // A long, large run: 64 robots for an hour of simulated time, every log on.
  test::writeFile(dir.file("long.json"), R"({"duration_s": 3600, "log_period_s": 0.001, "collisions": false,
      "defaults": {"controller": {"name": "constant_wheel_speeds", "params": {"left_steps_s": 100, "right_steps_s": 120}}},
      "random_start": {"count": 64, "min_separation_m": 0.05}})");
  // Killed at several instants, each once some rows have reached the file (not after a guessed time).
  for (const std::size_t after : {100U, 3000U, 20000U}) {
    const std::string out = dir.file("k" + std::to_string(after));
    const std::string when = "(killed after " + std::to_string(after) + " rows)";
    test::ChildProcess child(
        {cli(), "simulate", "--scenario", dir.file("long.json"), "--out", out, "--no-progress", "--no-plot"});
    ASSERT_TRUE(test::waitFor([&] { return test::countLines(out + "/trajectory.csv") > after; })) << child.output();
    child.signal(SIGKILL);
    ASSERT_TRUE(child.wait().has_value());
    ASSERT_TRUE(child.signaled()) << "the run should still have been going";
    EXPECT_GT(lines(test::readFile(out + "/trajectory.csv")).size(), after) << when;
    expectWholeLines(out + "/trajectory.csv", 10, when);
    expectWholeLines(out + "/diagnostics.csv", 3, when);
    EXPECT_EQ(lines(test::readFile(out + "/events.csv")).front().rfind("t,", 0), 0U) << "events.csv has its header";
    EXPECT_NE(test::readFile(out + "/log.txt").find("scenario \""), std::string::npos)
        << "log.txt holds what was logged before the kill " << when;
    EXPECT_TRUE(std::filesystem::exists(out + "/RUNNING")) << "the folder says the run did not end " << when;
    EXPECT_FALSE(std::filesystem::exists(out + "/metrics.json")) << when;
  }
}

TEST(Cli, AStudyKilledMidWayIsMarkedAndResumeFinishesIt) {
  test::TempDir dir;
  const std::string scenario = test::sourcePath("config/scenarios/formation.json");
  const std::string out = dir.file("st");
  test::ChildProcess child(
      {cli(), "study", "--no-progress", "--seeds", "12", "--jobs", "1", "--scenario", scenario, "--out", out});
  // Killed once a few runs are recorded (runs.jsonl holds a line per finished run).
  ASSERT_TRUE(test::waitFor([&] { return test::countLines(out + "/runs.jsonl") >= 3; })) << child.output();
  child.signal(SIGKILL);
  ASSERT_TRUE(child.wait().has_value());
  ASSERT_TRUE(child.signaled()) << "the study should still have been going: " << child.output();
  EXPECT_TRUE(std::filesystem::exists(out + "/RUNNING"));
  const std::size_t recorded = test::countLines(out + "/runs.jsonl");
  ASSERT_LT(recorded, 12U);
  const auto r = test::runCommand(cli() + " study --no-progress --seeds 12 --jobs 1 --resume --scenario " + scenario +
                                  " --out " + out + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("12 runs: " + std::to_string(12 - recorded) + " done now"), std::string::npos) << r.output;
  EXPECT_EQ(lines(test::readFile(out + "/runs.csv")).size(), 13U) << "a header and 12 rows";
  EXPECT_FALSE(std::filesystem::exists(out + "/RUNNING")) << "finished: the marker goes";
}

TEST(Cli, AFullDiskEndsSimulateAndStudyWithOneLineAndNoMetrics) {
  test::TempDir dir;
  test::writeFile(dir.file("long.json"), R"({"duration_s": 600, "log_period_s": 0.001,
      "defaults": {"controller": {"name": "constant_wheel_speeds"}}, "random_start": {"count": 16}})");
  // RLIMIT_FSIZE with SIGXFSZ ignored: writes past 100 kB fail with EFBIG, as on a full disk.
  const std::string limit = "sh -c \"trap '' XFSZ; ulimit -f 200; exec " + cli();
  const auto r = test::runCommand(limit + " simulate --no-progress --scenario " + dir.file("long.json") + " --out " +
                                  dir.file("sim") + "\" 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const auto errors = lines(r.output);
  EXPECT_EQ(std::count_if(errors.begin(), errors.end(),
                          [](const std::string& l) { return l.find(": error: ") != std::string::npos; }),
            1)
      << r.output;
  EXPECT_NE(r.output.find("trajectory.csv: write failed: File too large"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("sim/metrics.json")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("sim/RUNNING")));
  const auto s = test::runCommand(limit + " study --no-progress --seeds 2 --jobs 1 --scenario " +
                                  dir.file("long.json") + " --out " + dir.file("st") + "\" 2>&1");
  EXPECT_EQ(s.exit_code, 1) << s.output;
  EXPECT_NE(s.output.find("the study stopped with 0 of 2 runs recorded"), std::string::npos) << s.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("st/runs.csv"))) << "no tables of a study that could not run";
  EXPECT_TRUE(std::filesystem::exists(dir.file("st/RUNNING")));
}

TEST(Cli, SigintStopsCleanlyAndWritesMetrics) {
  test::TempDir dir;
  test::writeFile(dir.file("long.json"), R"({"duration_s": 36000,
      "defaults": {"controller": {"name": "constant_wheel_speeds"}}, "random_start": {"count": 8}})");
  test::ChildProcess child(
      {cli(), "simulate", "--scenario", dir.file("long.json"), "--out", dir.file("i"), "--no-progress"});
  // The CLI installs its SIGINT handler before the simulation creates trajectory.csv, so rows in
  // that file prove the handler is in place (a SIGINT sent earlier would kill the child), and
  // rows past the first record (8 robots at t = 0) prove the simulation has stepped.
  ASSERT_TRUE(test::waitFor([&] { return test::countLines(dir.file("i/trajectory.csv")) > 1 + 2 * 8; }))
      << child.output();
  child.signal(SIGINT);
  const auto code = child.wait();
  ASSERT_TRUE(code.has_value()) << "the run did not end after SIGINT";
  ASSERT_FALSE(child.signaled()) << child.output();
  EXPECT_EQ(*code, 130) << child.output();
  const auto m = nlohmann::json::parse(test::readFile(dir.file("i/metrics.json")));
  EXPECT_TRUE(m.at("interrupted").get<bool>());
  EXPECT_GT(m.at("duration_s").get<double>(), 0.0);
}

}  // namespace
}  // namespace morepucks
