// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/sim/benchmark_scenarios.hpp"
#include "morepucks/sim/scenario.hpp"

#include "support/test_support.hpp"

namespace morepucks::sim {
namespace {

TEST(Scenario, ShippedScenariosLoad) {
  for (const char* name : {"config/scenarios/rendezvous.json", "config/scenarios/formation.json"}) {
    const Scenario s = loadScenario(test::sourcePath(name));
    EXPECT_EQ(s.robots.size(), 8U) << name;
    for (const auto& r : s.robots) {
      EXPECT_TRUE(s.arena.inside(r.initial_pose.position(), 0.15)) << name;
    }
  }
}

TEST(Scenario, RandomStartsAreSeededAndSeparated) {
  const std::string text = test::readFile(test::sourcePath("config/scenarios/rendezvous.json"));
  const Scenario a = parseScenario(text, "r", 3);
  const Scenario b = parseScenario(text, "r", 3);
  const Scenario c = parseScenario(text, "r", 4);
  ASSERT_EQ(a.robots.size(), c.robots.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    EXPECT_EQ(a.robots[i].initial_pose, b.robots[i].initial_pose);
    differs = differs || !(a.robots[i].initial_pose == c.robots[i].initial_pose);
    for (std::size_t j = i + 1; j < a.robots.size(); ++j) {
      EXPECT_GE(distance(a.robots[i].initial_pose.position(), a.robots[j].initial_pose.position()), 0.3);
    }
  }
  EXPECT_TRUE(differs);
}

TEST(Scenario, TheRecordedDocumentOfASeedOverrideReproducesTheRun) {
  // scenario.json of a run is the parsed document: with --seed (or a study's seed) it must say the
  // seed the run used, so that the recorded file gives the same random starts.
  const std::string text = test::readFile(test::sourcePath("config/scenarios/rendezvous.json"));
  const Scenario run = parseScenario(text, "r", 7);
  EXPECT_EQ(run.document.at("seed").get<std::uint64_t>(), 7U);
  const Scenario again = parseScenario(run.document.dump(), "scenario.json", std::nullopt);
  EXPECT_EQ(again.seed, 7U);
  ASSERT_EQ(again.robots.size(), run.robots.size());
  for (std::size_t i = 0; i < run.robots.size(); ++i) {
    EXPECT_EQ(again.robots[i].initial_pose, run.robots[i].initial_pose) << i;
  }
}

struct BadCase {
  const char* json;
  const char* message;
};

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, NamesFieldAndExpectation) {
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(GetParam().json, "bad.json"), ConfigError, GetParam().message);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadScenario,
    ::testing::Values(
        BadCase{R"({"duraton_s": 5})", "bad.json: /duraton_s: unknown field \"duraton_s\""},
        BadCase{R"({"dt_s": -1})", "/dt_s: expected a number in"},
        BadCase{R"({"name": "../../etc"})", "bad.json: /name: expected a name usable as one folder name"},
        BadCase{R"({"name": ""})", "bad.json: /name: expected a name usable as one folder name"},
        BadCase{R"({"robots": []})", "the scenario has no robots"},
        BadCase{R"({"robots": [{"id": 1, "pose": [0.5, 0.5, 0]}]})", "robot has no controller"},
        BadCase{R"({"defaults": {"controller": {"name": "warp_drive"}}, "robots": [{"id": 1, "pose": [1, 1, 0]}]})",
                "/defaults/controller/name: expected the name of a registered controller"},
        BadCase{R"({"defaults": {"controller": {"name": "go_to_goal", "params": {"gain_1_s": -1}}},
                    "robots": [{"id": 1, "pose": [1, 1, 0]}]})",
                "/defaults/controller/params/gain_1_s: parameter \"gain_1_s\""},
        BadCase{R"({"defaults": {"controller": {"name": "stop"}},
                    "robots": [{"id": 1, "pose": [1, 1, 0]}, {"id": 1, "pose": [0.5, 1, 0]}]})",
                "/robots/1/id: robot id 1 is used twice"},
        BadCase{R"({"defaults": {"controller": {"name": "stop"}}, "robots": [{"id": 1, "pose": [3, 1, 0]}]})",
                "/robots/0/pose: initial pose lies outside the arena"},
        BadCase{R"({"defaults": {"model": {"type": "tank"}, "controller": {"name": "stop"}}})",
                "/defaults/model/type: expected one of \"epuck\""},
        BadCase{R"({"defaults": {"controller": {"name": "stop"}},
                    "random_start": {"count": 50, "min_separation_m": 1.0}})",
                "/random_start: cannot place 50 robots"},
        BadCase{R"({"channel": {"sensing_range_m": 0.05}, "defaults": {"controller": {"name": "stop"}},
                    "random_start": {"count": 4, "min_separation_m": 0.2, "require_connected": true}})",
                "no connected layout"},
        BadCase{"{\"robots\": [1, 2,]}", "invalid JSON at line 1"}));

TEST(Scenario, MissingFileIsNamed) {
  MOREPUCKS_EXPECT_THROW_WITH(loadScenario("/no/such/scenario.json"), ConfigError, "/no/such/scenario.json");
}

TEST(BenchmarkScenario, KeepsTheDensityOfEightRobotsInTheLabArena) {
  const BenchmarkArenaSize base = benchmarkArenaSize(8);
  EXPECT_DOUBLE_EQ(base.width_m, 2.0);
  EXPECT_DOUBLE_EQ(base.height_m, 1.5);
  for (std::size_t n : {1U, 128U, 1000U}) {
    const Scenario s = benchmarkScenario(n, 0.05, 1.0);
    ASSERT_EQ(s.robots.size(), n);
    EXPECT_NEAR(s.arena.width_m * s.arena.height_m / static_cast<double>(n), 3.0 / 8.0, 1e-9) << n;
    EXPECT_NEAR(s.arena.width_m / s.arena.height_m, 2.0 / 1.5, 1e-9) << n;
    EXPECT_EQ(s.channel.sensing_range_m, 0.3);
    EXPECT_EQ(s.dt_s, 0.001);
    for (const auto& r : s.robots) {
      EXPECT_TRUE(s.arena.inside(r.initial_pose.position(), 0.1)) << n;
      EXPECT_EQ(r.model.kind, ModelKind::epuck);
    }
  }
}

}  // namespace
}  // namespace morepucks::sim
