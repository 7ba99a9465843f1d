// SPDX-License-Identifier: GPL-3.0-or-later
// Robots that join and leave a simulation at given times, random start groups, and the metrics a
// run adds (join/leave times, control effort, obstacle clearance), against hand-computed values.
#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/sim_runner.hpp"
#include "morepucks/sim/simulator.hpp"

#include "support/test_support.hpp"

namespace morepucks::group_test {

/// Counts its own steps since reset and reports what the framework tells it about the group.
class StepCounter final : public control::ControlFunction {
 public:
  struct Params {
    double vx_m_s;
    double vy_m_s;
    void fields(control::ParamFields& f) {
      f.real(vx_m_s, "vx_m_s", 0.0, -1.0, 1.0, "m/s", "x velocity");
      f.real(vy_m_s, "vy_m_s", 0.0, -1.0, 1.0, "m/s", "y velocity");
    }
  };
  explicit StepCounter(const Params& p) : vx_(p.vx_m_s), vy_(p.vy_m_s) {}
  static control::ControllerDescription describe() {
    return {"test_step_counter", "test", "constant velocity; reports its step count and the group it sees",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }
  void reset(const control::ResetContext& ctx) override {
    steps_ = 0;
    declared_ = static_cast<double>(ctx.group.size());
  }
  control::ControlOutput step(const control::ControlInput& in) override {
    ++steps_;
    control::ControlOutput out{control::Command::velocity({vx_, vy_}), {}, {}};
    out.diagnostics = {{"steps", static_cast<double>(steps_)},
                       {"active", static_cast<double>(in.active.size())},
                       {"neighbours", static_cast<double>(in.neighbours.size())},
                       {"declared", declared_}};
    return out;
  }

 private:
  double vx_, vy_;
  int steps_ = 0;
  double declared_ = 0.0;
};

class ForceOnly final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit ForceOnly(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_force_only", "test", "always a force", control::ViewScope::neighbourhood,
            control::CommandKind::force};
  }
  control::ControlOutput step(const control::ControlInput& /*in*/) override {
    return {control::Command::force({1.0, 0.0}), {}, {}};
  }
};

/// Reports the IR readings it is given (or -1 when it has none), declaring that it reads them
/// (test_ir_probe) or not (test_undeclared_ir_probe).
template <bool Declares>
class IrProbe final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit IrProbe(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {Declares ? "test_ir_probe" : "test_undeclared_ir_probe",
            "test",
            "reports IR0 and IR3",
            control::ViewScope::neighbourhood,
            control::CommandKind::velocity,
            Declares};
  }
  control::ControlOutput step(const control::ControlInput& in) override {
    control::ControlOutput out{control::Command::velocity({0.0, 0.0}), {}, {}};
    out.diagnostics = {{"ir0", in.proximity ? (*in.proximity)[0] : -1.0},
                       {"ir3", in.proximity ? (*in.proximity)[3] : -1.0}};
    return out;
  }
};

}  // namespace morepucks::group_test
MOREPUCKS_REGISTER_CONTROLLER(morepucks::group_test::IrProbe<false>);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::group_test::StepCounter);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::group_test::IrProbe<true>);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::group_test::ForceOnly);

namespace morepucks::sim {
namespace {

double diagnostic(const SimRobot& r, const std::string& name) {
  for (const auto& d : r.diagnostics) {
    if (d.name == name) {
      return d.value;
    }
  }
  return std::nan("");
}

const char* kJoinLeave = R"({"duration_s": 3, "control_period_s": 0.05, "log_period_s": 0.1, "collisions": false,
    "channel": {"sensing_range_m": 1.0},
    "defaults": {"model": {"type": "single_integrator"}, "controller": {"name": "test_step_counter"}},
    "robots": [{"id": 1, "pose": [0.5, 0.5, 0]},
               {"id": 2, "pose": [0.8, 0.5, 0], "active_from_s": 1.0, "active_until_s": 2.0}]})";

TEST(GroupChanges, AnInactiveRobotIsAbsentAndTheOthersKeepTheirState) {
  Simulator sim(parseScenario(kJoinLeave, "t.json"));
  sim.runUntil(0.5);
  const SimRobot& one = sim.robots()[0];
  EXPECT_FALSE(sim.robots()[1].active);
  EXPECT_EQ(diagnostic(one, "neighbours"), 0.0) << "robot 2 is not perceived before it joins";
  EXPECT_EQ(diagnostic(one, "active"), 1.0);
  EXPECT_EQ(diagnostic(one, "declared"), 2.0) << "ResetContext::group keeps every declared robot";
  sim.runUntil(1.5);
  EXPECT_TRUE(sim.robots()[1].active);
  EXPECT_EQ(diagnostic(one, "neighbours"), 1.0);
  EXPECT_EQ(diagnostic(one, "active"), 2.0);
  EXPECT_EQ(diagnostic(one, "steps"), 30.0) << "robot 1 was not reset when robot 2 joined (ticks at 0 .. 1.45 s)";
  EXPECT_EQ(diagnostic(sim.robots()[1], "steps"), 10.0) << "robot 2 starts counting when it joins (1.0 .. 1.45 s)";
  sim.runUntil(2.5);
  EXPECT_FALSE(sim.robots()[1].active);
  EXPECT_EQ(diagnostic(one, "neighbours"), 0.0) << "robot 2 is gone";
  EXPECT_EQ(diagnostic(one, "steps"), 50.0);
  EXPECT_EQ(sim.truth().robots.size(), 1U);
  const auto events = sim.takeEvents();
  ASSERT_EQ(events.size(), 2U);
  EXPECT_EQ(events[0].kind, EventKind::robot_joined);
  EXPECT_NEAR(toSeconds(events[0].stamp), 1.0, 1e-9);
  EXPECT_EQ(events[1].kind, EventKind::robot_left);
  EXPECT_NEAR(toSeconds(events[1].stamp), 2.0, 1e-9);
}

TEST(GroupChanges, TrajectoryRowsCoverExactlyTheActiveWindowAndMetricsGiveTheTimes) {
  test::TempDir dir;
  SimulationOptions o;
  o.out_dir = dir.file("out");
  o.progress = false;
  o.plot = false;
  runSimulation(parseScenario(kJoinLeave, "t.json"), o);
  std::istringstream csv(test::readFile(dir.file("out/trajectory.csv")));
  std::string line;
  std::getline(csv, line);
  std::map<int, std::vector<double>> times;
  while (std::getline(csv, line)) {
    const double t = std::stod(line.substr(0, line.find(',')));
    const int robot = std::stoi(line.substr(line.find(',') + 1));
    times[robot].push_back(t);
  }
  ASSERT_EQ(times[2].size(), 10U) << "log ticks 1.0, 1.1, ..., 1.9";
  EXPECT_NEAR(times[2].front(), 1.0, 1e-9);
  EXPECT_NEAR(times[2].back(), 1.9, 1e-9);
  EXPECT_EQ(times[1].size(), 31U);
  const auto m = nlohmann::json::parse(test::readFile(dir.file("out/metrics.json")));
  EXPECT_NEAR(m.at("robot_times").at("2").at("joined_s").get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(m.at("robot_times").at("2").at("left_s").get<double>(), 2.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.at("robot_times").at("1").at("joined_s").get<double>(), 0.0);
  EXPECT_TRUE(m.at("robot_times").at("1").at("left_s").is_null());
}

TEST(GroupChanges, ARobotWhoseSpotIsTakenJoinsWhenItIsFree) {
  Simulator sim(parseScenario(R"({"duration_s": 2, "collisions": false,
      "defaults": {"model": {"type": "single_integrator"}, "controller": {"name": "test_step_counter"}},
      "robots": [{"id": 1, "pose": [1.0, 1.0, 0], "active_until_s": 1.0},
                 {"id": 2, "pose": [1.02, 1.0, 0], "active_from_s": 0.5}]})",
                              "t.json"));
  sim.runUntil(0.8);
  EXPECT_FALSE(sim.robots()[1].active);
  sim.runUntil(1.2);
  EXPECT_TRUE(sim.robots()[1].active);
  const auto events = sim.takeEvents();
  ASSERT_EQ(events.size(), 3U);
  EXPECT_EQ(events[0].kind, EventKind::join_delayed);
  EXPECT_NEAR(toSeconds(events[0].stamp), 0.5, 1e-9);
  EXPECT_EQ(events[1].kind, EventKind::robot_left);
  EXPECT_EQ(events[2].kind, EventKind::robot_joined);
  EXPECT_NEAR(toSeconds(events[2].stamp), 1.0, 1e-9);
  EXPECT_NEAR(*sim.robots()[1].joined_at_s, 1.0, 1e-9);
}

TEST(GroupChanges, RandomStartGroupsHonourRegionTimeAndClearance) {
  const Scenario s = parseScenario(R"({"seed": 4,
      "geometry": {"ring": {"type": "circle", "center_m": [1.0, 0.75], "radius_m": 0.4}},
      "defaults": {"controller": {"name": "stop"}},
      "random_start": [
        {"count": 3, "region_m": [0.2, 0.2, 0.8, 0.6], "min_separation_m": 0.1},
        {"count": 3, "active_from_s": 20, "min_separation_m": 0.1, "clear_of": {"geometry": "ring", "distance_m": 0.15}}]})",
                                   "t.json");
  ASSERT_EQ(s.robots.size(), 6U);
  for (std::size_t i = 0; i < 3; ++i) {
    const Vec2 p = s.robots[i].initial_pose.position();
    EXPECT_TRUE(p.x >= 0.2 && p.x <= 0.8 && p.y >= 0.2 && p.y <= 0.6) << i;
    EXPECT_EQ(s.robots[i].active_from_s, 0.0);
  }
  for (std::size_t i = 3; i < 6; ++i) {
    const Vec2 p = s.robots[i].initial_pose.position();
    EXPECT_GE(std::abs(distance(p, {1.0, 0.75}) - 0.4), 0.15) << "off the ring by at least 0.15 m";
    EXPECT_EQ(s.robots[i].active_from_s, 20.0);
    EXPECT_EQ(s.robots[i].id.value, static_cast<int>(i + 1));
  }
}

/// lambda_2 of the weighted graph, computed here from the formula (w = Delta^(d²/R²) within R).
double weightedLambda2(const std::vector<Vec2>& p, double range, double delta) {
  const auto n = static_cast<Eigen::Index>(p.size());
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double d = distance(p[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(j)]);
      if (i != j && d <= range) {
        l(i, j) = -std::pow(delta, d * d / (range * range));
        l(i, i) -= l(i, j);
      }
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(l);
  return eig.eigenvalues()(1);
}

TEST(GroupChanges, RandomStartCanRequireTheWeightedLambda2) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Scenario s = parseScenario(R"({"channel": {"sensing_range_m": 0.6},
        "defaults": {"controller": {"name": "stop"}},
        "random_start": {"count": 6, "region_m": [0.5, 0.4, 1.5, 1.1], "min_separation_m": 0.12, "min_lambda2": 0.8}})",
                                     "t.json", seed);
    std::vector<Vec2> p;
    for (const auto& r : s.robots) {
      p.push_back(r.initial_pose.position());
    }
    EXPECT_GT(weightedLambda2(p, 0.6, 0.1), 0.8) << "seed " << seed;
  }
}

TEST(GroupChanges, BadTimesAndNamesAreOneLineErrorsNamingTheField) {
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(R"({"defaults": {"controller": {"name": "stop"}},
      "robots": [{"id": 1, "pose": [1, 1, 0], "active_from_s": 5, "active_until_s": 2}]})",
                                            "t.json"),
                              ConfigError, "t.json: /robots/0/active_until_s: active_until_s (2 s) must be after");
  MOREPUCKS_EXPECT_THROW_WITH(
      parseScenario(R"({"geometry": {"ring": {"type": "circle", "center_m": [1, 0.75], "radius_m": 0.3}},
      "defaults": {"controller": {"name": "stop"}},
      "random_start": [{"count": 2, "clear_of": {"geometry": "rnig", "distance_m": 0.1}}]})",
                    "t.json"),
      ConfigError, "t.json: /random_start/0/clear_of/geometry: no geometry named \"rnig\"");
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(R"({"defaults": {"model": {"lagrangian": {"nu_dot_rad_s": 1}},
      "controller": {"name": "stop"}}, "robots": [{"id": 1, "pose": [1, 1, 0]}]})",
                                            "t.json"),
                              ConfigError, "t.json: /defaults/model/lagrangian:");
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(R"({"defaults": {"controller": {"name": "stop"}},
      "random_start": {"count": 3, "min_lambda2": 0.5}})",
                                            "t.json"),
                              ConfigError, "t.json: /random_start/min_lambda2: min_lambda2 needs a finite");
}

TEST(GroupChanges, AModelThatRefusesTheCommandKindStopsTheRobotWithAnEvent) {
  Simulator sim(parseScenario(R"({"duration_s": 1,
      "defaults": {"model": {"type": "single_integrator"}, "controller": {"name": "test_force_only"}},
      "robots": [{"id": 1, "pose": [1, 1, 0]}]})",
                              "t.json"));
  sim.runUntil(0.5);
  EXPECT_TRUE(sim.robots()[0].halted);
  const auto events = sim.takeEvents();
  ASSERT_EQ(events.size(), 1U);
  EXPECT_EQ(events[0].kind, EventKind::refused_command);
  EXPECT_NE(events[0].message.find("a force command, which model single_integrator does not accept (it takes "
                                   "velocity, acceleration, unicycle, wheel_speeds)"),
            std::string::npos)
      << events[0].message;
  EXPECT_EQ(sim.robots()[0].body.pose().x_m, 1.0);
}

TEST(GroupChanges, RandomObstaclesKeepTheirRadiiAndClearOfEveryStart) {
  const char* text = R"({"seed": 9, "defaults": {"controller": {"name": "stop"}},
      "robots": [{"id": 1, "pose": [1.0, 0.75, 0]}],
      "random_obstacles": {"count": 6, "radius_m": [0.04, 0.08], "clearance_m": 0.12},
      "random_start": {"count": 5, "min_separation_m": 0.1}})";
  const Scenario s = parseScenario(text, "t.json");
  ASSERT_EQ(s.arena.obstacles.size(), 6U);
  for (std::size_t k = 0; k < s.arena.obstacles.size(); ++k) {
    const auto& c = std::get<CircleObstacle>(s.arena.obstacles[k]);
    EXPECT_GE(c.radius_m, 0.04);
    EXPECT_LE(c.radius_m, 0.08);
    EXPECT_TRUE(s.arena.inside(c.center_m, c.radius_m)) << "inside the walls";
    for (const auto& r : s.robots) {
      EXPECT_GE(distance(c.center_m, r.initial_pose.position()) - c.radius_m, 0.12 - 1e-12)
          << "obstacle " << k << " vs robot " << r.id.value;
    }
    for (std::size_t j = 0; j < k; ++j) {
      const auto& o = std::get<CircleObstacle>(s.arena.obstacles[j]);
      EXPECT_GE(distance(c.center_m, o.center_m) - o.radius_m - c.radius_m, 0.12 - 1e-12);
    }
  }
  const Scenario again = parseScenario(text, "t.json");
  EXPECT_EQ(std::get<CircleObstacle>(again.arena.obstacles[3]).center_m,
            std::get<CircleObstacle>(s.arena.obstacles[3]).center_m)
      << "the same seed gives the same obstacles";
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(R"({"defaults": {"controller": {"name": "stop"}},
      "robots": [{"id": 1, "pose": [1.0, 0.75, 0]}], "random_obstacles": {"count": 2, "radius_m": [0.1, 0.05]}})",
                                            "t.json"),
                              ConfigError, "t.json: /random_obstacles/radius_m: expected [min, max] radii");
}

TEST(Proximity, AnEpuckFacingAWallSeesItsIrReadingsAndAPointRobotNone) {
  // Robot 1 faces the right wall with 10 mm between body and wall; robot 2 is a single integrator.
  Simulator sim(parseScenario(R"({"duration_s": 1, "defaults": {"controller": {"name": "test_ir_probe"}},
      "robots": [{"id": 1, "pose": [1.955, 0.75, 0]},
                 {"id": 2, "pose": [0.5, 0.5, 0], "model": {"type": "single_integrator"}}]})",
                              "t.json"));
  sim.runUntil(0.2);
  const ProximityModel model;
  // IR0 points 0.30 rad right of the heading: its ray meets the wall at 10 mm / cos(0.30) - the
  // gap along the axis from a sensor on the body circle (independent closed form of the geometry).
  const double sensor_x = 1.955 + 0.035 * std::cos(-0.30);
  const double along_axis = (2.0 - sensor_x) / std::cos(0.30);
  EXPECT_NEAR(diagnostic(sim.robots()[0], "ir0"), model.response(along_axis), 1.0);
  EXPECT_EQ(diagnostic(sim.robots()[0], "ir3"), 0.0) << "the back sensors see nothing";
  EXPECT_EQ(diagnostic(sim.robots()[1], "ir0"), -1.0) << "a point robot has no IR sensors";
  Simulator off(parseScenario(R"({"duration_s": 1, "proximity": {"enabled": false},
      "defaults": {"controller": {"name": "test_ir_probe"}}, "robots": [{"id": 1, "pose": [1.955, 0.75, 0]}]})",
                              "t.json"));
  off.runUntil(0.2);
  EXPECT_EQ(diagnostic(off.robots()[0], "ir0"), -1.0) << "\"proximity\": {\"enabled\": false} turns it off";
}

TEST(Proximity, OnlyControllersThatDeclareItGetIrReadingsAndTheOthersAreStillSeen) {
  // Robot 1 reads its IR sensors and faces robot 2, 10 mm ahead of it; robot 2's controller does not
  // declare that it reads them and faces robot 1.
  Simulator sim(parseScenario(R"({"duration_s": 1, "collisions": false, "robots": [
      {"id": 1, "pose": [1.0, 0.75, 0], "controller": {"name": "test_ir_probe"}},
      {"id": 2, "pose": [1.08, 0.75, 3.141592653589793], "controller": {"name": "test_undeclared_ir_probe"}}]})",
                              "t.json"));
  sim.runUntil(0.2);
  EXPECT_GT(diagnostic(sim.robots()[0], "ir0"), 0.0) << "robot 2's body is seen by robot 1's front sensor";
  EXPECT_EQ(diagnostic(sim.robots()[1], "ir0"), -1.0) << "no readings for a controller that does not read them";
  Simulator none(parseScenario(R"({"duration_s": 1, "defaults": {"controller": {"name": "test_undeclared_ir_probe"}},
      "robots": [{"id": 1, "pose": [1.955, 0.75, 0]}]})",
                               "t.json"));
  none.runUntil(0.2);
  EXPECT_EQ(diagnostic(none.robots()[0], "ir0"), -1.0) << "even facing a wall";
}

TEST(RunMetrics, ControlEffortAndObstacleClearanceMatchHandComputedValues) {
  test::TempDir dir;
  SimulationOptions o;
  o.out_dir = dir.file("out");
  o.progress = false;
  o.plot = false;
  // A single integrator at 0.05 m/s (|u| = 0.05) for 2 s at 20 Hz: effort 40 x 0.05 s x 0.05 m/s.
  // It moves along y past a circle obstacle centred 0.3 m to its side (radius 0.1, body 0.035):
  // closest at x distance 0.3 -> clearance 0.3 - 0.1 - 0.035.
  runSimulation(parseScenario(R"({"duration_s": 2,
      "arena": {"obstacles": [{"circle": {"center_m": [1.3, 0.75], "radius_m": 0.1}}]},
      "defaults": {"model": {"type": "single_integrator"},
                   "controller": {"name": "test_step_counter", "params": {"vy_m_s": 0.05}}},
      "robots": [{"id": 1, "pose": [1.0, 0.7, 0]}]})",
                              "t.json"),
                o);
  const auto m = nlohmann::json::parse(test::readFile(dir.file("out/metrics.json")));
  EXPECT_NEAR(m.at("control_effort").at("velocity").get<double>(), 40 * 0.05 * 0.05, 1e-12);
  EXPECT_NEAR(m.at("min_obstacle_clearance_m").get<double>(), 0.3 - 0.1 - 0.035, 1e-9);
  EXPECT_NEAR(m.at("diagnostics").at("steps").at("final").get<double>(), 40.0, 1e-12);

  test::TempDir dir2;
  o.out_dir = dir2.file("out");
  runSimulation(parseScenario(kJoinLeave, "t.json"), o);
  const auto m2 = nlohmann::json::parse(test::readFile(dir2.file("out/metrics.json")));
  EXPECT_TRUE(m2.at("min_obstacle_clearance_m").is_null()) << "no obstacles";
}

TEST(RunMetrics, MinControlledPointDistanceUsesEachRobotsLookahead) {
  test::TempDir dir;
  SimulationOptions o;
  o.out_dir = dir.file("out");
  o.progress = false;
  o.plot = false;
  // Two e-pucks at rest 0.3 m apart (lookahead 0.03 m), one facing +x, the other +y: controlled
  // points (1.03, 0.75) and (1.3, 0.78), by hand sqrt(0.27^2 + 0.03^2); the centres stay 0.3 m apart.
  runSimulation(parseScenario(R"({"duration_s": 0.5,
      "defaults": {"model": {"type": "epuck", "lookahead_m": 0.03}, "controller": {"name": "test_step_counter"}},
      "robots": [{"id": 1, "pose": [1.0, 0.75, 0]}, {"id": 2, "pose": [1.3, 0.75, 1.5707963267948966]}]})",
                              "t.json"),
                o);
  const auto m = nlohmann::json::parse(test::readFile(dir.file("out/metrics.json")));
  EXPECT_NEAR(m.at("min_controlled_point_distance_m").get<double>(), std::hypot(0.27, 0.03), 1e-6);
  EXPECT_NEAR(m.at("min_inter_robot_distance_m").get<double>(), 0.3, 1e-6);
}

}  // namespace
}  // namespace morepucks::sim
