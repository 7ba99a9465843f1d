// SPDX-License-Identifier: GPL-3.0-or-later
// Behaviour of the consensus laws on single integrators and on simulated e-pucks.
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "support/test_support.hpp"

namespace morepucks {
namespace {

// On an e-puck a planar law steers the point 3 cm ahead of the axle (the scenarios' lookahead_m).
Vec2 controlled(const Pose2D& p) {
  return p.position() + headingVector(p.theta_rad) * 0.03;
}

double controlledSpread(const sim::Simulator& sim) {
  std::vector<Vec2> pts;
  for (const auto& r : sim.robots()) {
    pts.push_back(controlled(r.body.pose()));
  }
  return spread(pts);
}

std::string scenarioText(const std::string& model, const std::string& controller, const std::string& params,
                         double range, double duration) {
  return R"({"duration_s": )" + std::to_string(duration) + R"(, "collisions": false, "channel": {"sensing_range_m": )" +
         std::to_string(range) + R"(}, "defaults": {"model": {"type": ")" + model + R"("}, "controller": {"name": ")" +
         controller + R"(", "params": )" + params +
         R"(}}, "robots": [
           {"id": 1, "pose": [0.4, 0.4, 0]}, {"id": 2, "pose": [0.9, 0.3, 1]}, {"id": 3, "pose": [1.5, 0.5, 2]},
           {"id": 4, "pose": [1.6, 1.1, 3]}, {"id": 5, "pose": [1.0, 1.2, -1]}, {"id": 6, "pose": [0.5, 1.0, -2]}]})";
}

TEST(ConsensusRendezvous, SingleIntegratorsMeetAtTheAverageOfTheStarts) {
  // No saturation anywhere: then the average of the positions is invariant (1^T L = 0).
  auto text = scenarioText("single_integrator", "consensus_rendezvous", R"({"gain_1_s": 0.2, "max_speed_m_s": 1.0})",
                           5.0, 40.0);
  text.replace(text.find(R"("type": "single_integrator")"), 27, R"("type": "single_integrator", "max_speed_m_s": 5)");
  const auto s = sim::parseScenario(text, "t");
  std::vector<Vec2> starts;
  for (const auto& r : s.robots) {
    starts.push_back(r.initial_pose.position());
  }
  sim::Simulator sim(s);
  sim.runUntil(40.0);
  const Vec2 c = centroid(starts);
  for (const auto& r : sim.robots()) {
    EXPECT_LT(distance(r.body.pose().position(), c), 1e-3);
  }
}

TEST(ConsensusRendezvous, EpucksGatherWithinRange) {
  const auto s = sim::parseScenario(
      scenarioText("epuck", "consensus_rendezvous", R"({"gain_1_s": 0.5, "max_speed_m_s": 0.1})", 0.8, 60.0), "t");
  sim::Simulator sim(s);
  const double before = controlledSpread(sim);
  sim.runUntil(60.0);
  EXPECT_GT(before, 0.5);
  EXPECT_LT(controlledSpread(sim), 0.005);
}

TEST(ConsensusRendezvous, SeparationKeepsTheBodiesApartNotJustTheControlledPoints) {
  // Two e-pucks 0.10 m apart facing away from each other: their controlled points (3 cm ahead of
  // each axle) are 0.16 m apart, beyond the 0.14 m separation, while their bodies are closer than
  // it. Without the consensus pull (gain 0) only the separation moves them: apart, until the bodies
  // are 0.14 m apart.
  const auto s = sim::parseScenario(R"({"duration_s": 10, "collisions": false, "channel": {"sensing_range_m": 1.0},
      "defaults": {"model": {"type": "epuck"}, "controller": {"name": "consensus_rendezvous",
                   "params": {"gain_1_s": 0.0, "max_speed_m_s": 0.1, "separation_m": 0.14}}},
      "robots": [{"id": 1, "pose": [0.95, 0.75, 3.14159265]}, {"id": 2, "pose": [1.05, 0.75, 0.0]}]})",
                                    "t");
  sim::Simulator sim(s);
  sim.runUntil(10.0);
  const double bodies_m = distance(sim.robots()[0].body.pose().position(), sim.robots()[1].body.pose().position());
  EXPECT_GT(bodies_m, 0.135) << "the bodies were pushed apart to the separation";
  EXPECT_LT(bodies_m, 0.16) << "and no further";
}

TEST(ConsensusRendezvous, DisconnectedGroupsMeetSeparately) {
  // With a 0.3 m range nobody sees anybody in this layout, except 1 and 2 (0.51 m apart: not even those).
  const auto s = sim::parseScenario(
      scenarioText("single_integrator", "consensus_rendezvous", R"({"gain_1_s": 0.5})", 0.3, 10.0), "t");
  sim::Simulator sim(s);
  sim.runUntil(10.0);
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    EXPECT_LT(distance(sim.robots()[i].body.pose().position(), s.robots[i].initial_pose.position()), 1e-9);
  }
}

TEST(ConsensusFormation, RingFormsWithTheDesiredRelativePositions) {
  const auto s = sim::parseScenario(scenarioText("epuck", "consensus_formation",
                                                 R"({"gain_1_s": 0.5, "max_speed_m_s": 0.1, "shape": "ring",
                                                     "radius_m": 0.3})",
                                                 10.0, 90.0),
                                    "t");
  sim::Simulator sim(s);
  sim.runUntil(90.0);
  std::vector<Vec2> final_positions;
  for (const auto& r : sim.robots()) {
    final_positions.push_back(controlled(r.body.pose()));
  }
  const Vec2 c = centroid(final_positions);
  // The formation is p = alpha 1 + pbar: each robot at radius 0.3 m, at its slot's angle.
  for (std::size_t k = 0; k < final_positions.size(); ++k) {
    const Vec2 rel = final_positions[k] - c;
    EXPECT_NEAR(norm(rel), 0.3, 0.01) << "robot " << k;
    const double expected = kTwoPi * static_cast<double>(k) / 6.0;
    EXPECT_NEAR(std::remainder(std::atan2(rel.y, rel.x) - expected, kTwoPi), 0.0, 0.05) << "robot " << k;
  }
}

double diagnostic(const control::ControlOutput& out, const std::string& name) {
  for (const auto& d : out.diagnostics) {
    if (d.name == name) return d.value;
  }
  ADD_FAILURE() << "no diagnostic " << name;
  return std::nan("");
}

TEST(ConsensusFormation, ReportsTheTargetWhereItsFormationErrorVanishes) {
  const auto& reg = control::ControllerRegistry::instance();
  auto f = reg.create("consensus_formation",
                      reg.resolve("consensus_formation", {{"shape", std::string("line")}, {"spacing_m", 0.2}}));
  control::ResetContext ctx;
  ctx.self = RobotId{1};
  ctx.group = {RobotId{1}, RobotId{2}, RobotId{3}};
  f->reset(ctx);
  control::ControlInput in;
  in.self = RobotId{1};
  in.pose = {0.5, 0.5, 0.3};
  in.lookahead_m = 0.03;
  in.group_size = 3;
  in.neighbours = {{RobotId{2}, {1.0, 0.9, 1.0}, {}, 0.0, 0.6}, {RobotId{3}, {1.3, 0.6, -2.0}, {}, 0.0, 0.8}};
  const auto first = f->step(in);
  EXPECT_GT(diagnostic(first, "formation_error_m"), 0.1);
  const Vec2 target{diagnostic(first, "target_x_m"), diagnostic(first, "target_y_m")};
  // Put the robot's controlled point on the target: no error, no command.
  in.pose = {target.x - 0.03 * std::cos(0.3), target.y - 0.03 * std::sin(0.3), 0.3};
  in.step = 1;
  const auto second = f->step(in);
  EXPECT_NEAR(diagnostic(second, "target_x_m"), target.x, 1e-12);
  EXPECT_NEAR(norm(second.command.planar), 0.0, 1e-9);
}

TEST(ConsensusFormation, CustomShapeNeedsOneOffsetPerRobot) {
  // Caught when the scenario is read (every controller is reset once there), naming where.
  MOREPUCKS_EXPECT_THROW_WITH(
      sim::parseScenario(scenarioText("single_integrator", "consensus_formation",
                                      R"({"shape": "custom", "offsets_m": [0, 0, 1, 1]})", 10.0, 1.0),
                         "t"),
      ConfigError, "t: /defaults/controller/params: formation shape \"custom\" needs 12 values");
}

TEST(GoToGoal, EpuckReachesTheGoal) {
  const auto s = sim::parseScenario(
      R"({"duration_s": 30, "defaults": {"controller": {"name": "go_to_goal", "params": {"goal_x_m": 1.5, "goal_y_m": 1.0}}},
          "robots": [{"id": 3, "pose": [0.3, 0.3, 3.0]}]})",
      "t");
  sim::Simulator sim(s);
  sim.runUntil(30.0);
  const Vec2 ahead = controlled(sim.robots()[0].body.pose());
  EXPECT_LT(distance(ahead, {1.5, 1.0}), 0.011) << "the controlled point ahead of the axle reaches the goal";
}

}  // namespace
}  // namespace morepucks
