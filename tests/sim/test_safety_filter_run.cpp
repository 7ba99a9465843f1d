// SPDX-License-Identifier: GPL-3.0-or-later
// The safety filter in whole runs: the barrier condition checked on the logged trajectory (positions
// only, not the filter's code), a head-on swap that the right-hand rule resolves, the metrics it
// adds, the models it refuses, random goals, and the closest approach through the spatial grid
// against every pair.
#include <cmath>
#include <map>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/sim_runner.hpp"
#include "morepucks/sim/spatial_grid.hpp"

#include "support/test_support.hpp"

namespace morepucks::sim {
namespace {

/// trajectory.csv as time -> robot -> position.
std::map<double, std::map<int, Vec2>> positions(const std::string& path) {
  std::istringstream csv(test::readFile(path));
  std::string line;
  std::getline(csv, line);
  std::map<double, std::map<int, Vec2>> out;
  while (std::getline(csv, line)) {
    std::istringstream row(line);
    std::string t, robot, x, y;
    std::getline(row, t, ',');
    std::getline(row, robot, ',');
    std::getline(row, x, ',');
    std::getline(row, y, ',');
    out[std::stod(t)][std::stoi(robot)] = {std::stod(x), std::stod(y)};
  }
  return out;
}

nlohmann::json run(const std::string& text, const std::string& dir) {
  SimulationOptions o;
  o.out_dir = dir;
  o.progress = false;
  o.plot = false;
  o.console_log = false;
  runSimulation(parseScenario(text, "t.json"), o);
  return nlohmann::json::parse(test::readFile(dir + "/metrics.json"));
}

// Four single integrators cross the middle pairwise head-on; no noise, no delay, no collisions
// to push them apart: only the filter keeps them away from each other.
const char* kCross = R"({"duration_s": 20, "control_period_s": 0.05, "log_period_s": 0.05, "collisions": false,
    "safety_filter": {"enabled": true, "safety_distance_m": 0.1, "gain": 10000},
    "defaults": {"model": {"type": "single_integrator", "max_speed_m_s": 0.15}},
    "robots": [
      {"id": 1, "pose": [0.6, 0.75, 0], "controller": {"name": "go_to_goal", "params": {"goal_x_m": 1.4, "goal_y_m": 0.75}}},
      {"id": 2, "pose": [1.4, 0.75, 0], "controller": {"name": "go_to_goal", "params": {"goal_x_m": 0.6, "goal_y_m": 0.75}}},
      {"id": 3, "pose": [1.0, 0.35, 0], "controller": {"name": "go_to_goal", "params": {"goal_x_m": 1.0, "goal_y_m": 1.15}}},
      {"id": 4, "pose": [1.0, 1.15, 0], "controller": {"name": "go_to_goal", "params": {"goal_x_m": 1.0, "goal_y_m": 0.35}}}]})";

TEST(SafetyFilterRun, TheLoggedTrajectoryKeepsTheBarrierAndEveryRobotArrives) {
  test::TempDir dir;
  const nlohmann::json m = run(kCross, dir.file("on"));
  const auto traj = positions(dir.file("on/trajectory.csv"));
  const double d = 0.1;
  const double gain = 1e4;
  double closest = 1e9;
  for (auto it = traj.begin(); std::next(it) != traj.end(); ++it) {
    const auto& now = it->second;
    const auto& next = std::next(it)->second;
    const double dt = std::next(it)->first - it->first;
    for (const auto& [i, p] : now) {
      for (const auto& [j, q] : now) {
        if (j <= i) continue;
        const double h = distance(p, q) * distance(p, q) - d * d;
        const double h_next = distance(next.at(i), next.at(j)) * distance(next.at(i), next.at(j)) - d * d;
        // held constant over a control period, the two shares give dh/dt >= -gain h^3 at its start;
        // h is convex in time along straight motion, so the period's change is at least that rate
        // (less the CSV's rounding of positions to 1e-6 m)
        EXPECT_GE(h_next - h, -gain * h * h * h * dt - 1e-6) << "robots " << i << ", " << j << " at t=" << it->first;
        closest = std::min(closest, distance(p, q));
      }
    }
  }
  EXPECT_GE(closest, d - 1e-6);
  EXPECT_GE(m.at("min_inter_robot_distance_m").get<double>(), d - 1e-6) << "checked at every physics step";
  EXPECT_EQ(m.at("goals_reached_fraction"), 1.0) << "the right-hand rule resolves the crossing";
  EXPECT_EQ(m.at("goal_reached_s").size(), 4U);
  EXPECT_GT(m.at("safety_filter").at("active_fraction").get<double>(), 0.0);
  EXPECT_GT(m.at("safety_filter").at("deviation").at("integral").get<double>(), 0.0);
  EXPECT_EQ(m.at("safety_filter").at("infeasible_count"), 0.0);

  std::string off = kCross;
  off.replace(off.find("\"enabled\": true"), 15, "\"enabled\": false");
  const nlohmann::json m_off = run(off, dir.file("off"));
  EXPECT_LT(m_off.at("min_inter_robot_distance_m").get<double>(), 0.01) << "without it they meet in the middle";
  EXPECT_FALSE(m_off.contains("safety_filter"));
}

TEST(SafetyFilterRun, ASecondOrderModelIsRefusedNamingTheRobot) {
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(R"({"safety_filter": {"enabled": true},
        "robots": [{"id": 1, "pose": [0.5, 0.5, 0], "controller": {"name": "go_to_goal"}},
                   {"id": 7, "pose": [1.0, 0.5, 0], "model": {"type": "double_integrator"}, "controller": {"name": "go_to_goal"}}]})",
                                            "t.json"),
                              ConfigError,
                              "t.json: /safety_filter: the safety filter keeps single integrators and e-pucks safe; "
                              "robot 7 is a double_integrator");
  EXPECT_NO_THROW(parseScenario(R"({"safety_filter": {"enabled": false},
        "robots": [{"id": 7, "pose": [1.0, 0.5, 0], "model": {"type": "double_integrator"}, "controller": {"name": "go_to_goal"}}]})",
                                "t.json"))
      << "a filter that is off refuses nothing";
}

TEST(SafetyFilterRun, RobotsOfOtherControlledPointOffsetsAreRefused) {
  MOREPUCKS_EXPECT_THROW_WITH(
      parseScenario(R"({"safety_filter": {"enabled": true},
        "robots": [{"id": 1, "pose": [0.5, 0.5, 0], "controller": {"name": "go_to_goal"}},
                   {"id": 2, "pose": [1.0, 0.5, 0], "model": {"type": "single_integrator"}, "controller": {"name": "go_to_goal"}}]})",
                    "t.json"),
      ConfigError, "t.json: /safety_filter: the safety filter needs one controlled-point offset for every robot");
}

TEST(SafetyFilterRun, RandomGoalsComeFromTheSeedApartAndInTheRegion) {
  const char* text = R"({"safety_filter": {"enabled": true, "safety_distance_m": 0.2},
    "defaults": {"controller": {"name": "go_to_goal"}},
    "random_start": {"count": 10, "min_separation_m": 0.15},
    "random_goals": {"region_m": [0.5, 0.25, 1.5, 1.25], "min_separation_m": 0.1}})";
  const Scenario a = parseScenario(text, "g.json", 1);
  const Scenario again = parseScenario(text, "g.json", 1);
  const Scenario b = parseScenario(text, "g.json", 2);
  std::vector<Vec2> goals;
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    const Vec2 g{a.robots[i].params.real("goal_x_m"), a.robots[i].params.real("goal_y_m")};
    EXPECT_GE(g.x, 0.5);
    EXPECT_LE(g.x, 1.5);
    EXPECT_GE(g.y, 0.25);
    EXPECT_LE(g.y, 1.25);
    for (const Vec2& q : goals) {
      EXPECT_GE(distance(g, q), 0.26) << "the controlled points' safety distance D_s + 2 l apart";
    }
    goals.push_back(g);
    EXPECT_EQ(again.robots[i].params.toJson(), a.robots[i].params.toJson());
    EXPECT_EQ(again.robots[i].initial_pose, a.robots[i].initial_pose);
  }
  EXPECT_NE(b.robots[0].params.toJson(), a.robots[0].params.toJson()) << "another seed, other goals";
  // a region along the walls: goals keep the filter's wall clearance D_s / 2 + l = 0.13 m
  const Scenario walls = parseScenario(R"({"safety_filter": {"enabled": true, "safety_distance_m": 0.2},
    "defaults": {"controller": {"name": "go_to_goal"}},
    "random_start": {"count": 4, "min_separation_m": 0.15},
    "random_goals": {"region_m": [0.01, 0.01, 1.99, 0.3], "min_separation_m": 0.1}})",
                                       "w.json");
  for (const auto& r : walls.robots) {
    EXPECT_TRUE(walls.arena.inside({r.params.real("goal_x_m"), r.params.real("goal_y_m")}, 0.13));
  }
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(R"({"arena": {"width_m": 0.25, "height_m": 1.5},
    "defaults": {"controller": {"name": "go_to_goal", "params": {"goal_x_m": 0.1}}},
    "robots": [{"id": 1, "pose": [0.1, 0.5, 0]}], "random_goals": {}})",
                                            "n.json"),
                              ConfigError, "n.json: /random_goals: expected a region_m");
}

TEST(SafetyFilterRun, TheClosestApproachOfFarPointsAndABadStartRange) {
  SpatialGrid grid;
  const std::vector<Vec2> far{{0.0, 0.0}, {3e6, 0.0}};
  EXPECT_EQ(minimumPairDistance(far, grid), 3e6) << "beyond the doubling: every pair";
  EXPECT_THROW(minimumPairDistance(far, grid, 0.0), InvalidArgument);
  EXPECT_THROW(minimumPairDistance(far, grid, std::nan("")), InvalidArgument);
}

TEST(SafetyFilterRun, TheClosestApproachThroughTheGridIsThatOfEveryPair) {
  std::mt19937_64 rng(5);
  SpatialGrid grid;
  for (int n : {0, 1, 2, 3, 10, 100, 400}) {
    for (double spread : {0.05, 1.0, 50.0}) {
      std::uniform_real_distribution<double> u(0.0, spread);
      std::vector<Vec2> pts(static_cast<std::size_t>(n));
      for (auto& p : pts) p = {u(rng), u(rng)};
      EXPECT_EQ(minimumPairDistance(pts, grid), minimumPairwiseDistance(pts)) << n << " points over " << spread << " m";
    }
  }
}

}  // namespace
}  // namespace morepucks::sim
