// SPDX-License-Identifier: GPL-3.0-or-later
// The one metrics writer: the common keys of every run, then the simulator's or the arena's.
#include <limits>

#include <gtest/gtest.h>

#include "morepucks/log/run_metrics.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::log {
namespace {

RunMetrics common() {
  RunMetrics m;
  m.name = "demo";
  m.source = "config/scenarios/demo.json";
  m.duration_s = 12.5;
  m.control_steps = 250;
  m.events = 3;
  m.robot_times[RobotId{2}] = {0.0, 4.0};
  m.group = {{"lambda2_min", 0.25}};
  return m;
}

TEST(RunMetrics, ASimulationIsNamedByItsScenarioAndWritesTheSimulatorPart) {
  RunMetrics m = common();
  SimulatorMetrics& s = m.simulator.emplace();
  s.seed = 7;
  s.min_inter_robot_distance_m = std::numeric_limits<double>::infinity();
  s.messages_sent = 10;
  s.messages_lost = 1;
  m.success = true;
  const nlohmann::json j = toJson(m);
  EXPECT_EQ(j.at("scenario"), "demo");
  EXPECT_FALSE(j.contains("experiment"));
  EXPECT_EQ(j.at("seed"), 7);
  EXPECT_TRUE(j.at("min_inter_robot_distance_m").is_null()) << "infinity is written as null";
  EXPECT_EQ(j.at("messages"), (nlohmann::json{{"sent", 10}, {"delivered", 0}, {"lost", 1}}));
  EXPECT_EQ(j.at("robot_times").at("2"), (nlohmann::json{{"joined_s", 0.0}, {"left_s", 4.0}}));
  EXPECT_EQ(j.at("lambda2_min"), 0.25) << "the group aggregates stand at the top level";
  EXPECT_EQ(j.at("success"), true);
  EXPECT_FALSE(j.contains("links"));
}

TEST(RunMetrics, AnArenaRunIsNamedByItsExperimentAndWritesTheArenaPart) {
  RunMetrics m = common();
  m.source = "simulated";
  ArenaMetrics& a = m.arena.emplace();
  a.frames_captured = 300;
  a.capture_fps = 29.5;
  a.links[RobotId{2}].state = "connected";
  a.links[RobotId{2}].battery = "3650 (87%)";
  const nlohmann::json j = toJson(m);
  EXPECT_EQ(j.at("experiment"), "demo");
  EXPECT_EQ(j.at("source"), "simulated");
  EXPECT_EQ(j.at("capture_fps"), 29.5);
  EXPECT_TRUE(j.at("capture_error").is_null());
  EXPECT_FALSE(j.contains("frames_processed")) << "before processing started";
  EXPECT_EQ(j.at("links").at("2").at("battery"), "3650 (87%)");
  EXPECT_FALSE(j.contains("success")) << "no criterion, no verdict";
  EXPECT_FALSE(j.contains("seed"));
}

TEST(RunMetrics, RefusesMetricsOfNoRunnerOrOfBoth) {
  RunMetrics m = common();
  EXPECT_THROW((void)toJson(m), InvalidArgument);
  m.simulator.emplace();
  m.arena.emplace();
  EXPECT_THROW((void)toJson(m), InvalidArgument);
}

}  // namespace
}  // namespace morepucks::log
