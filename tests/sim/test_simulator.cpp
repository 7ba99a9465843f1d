// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "support/test_support.hpp"

namespace morepucks::test_controllers {

// Misbehaving control functions, registered only in this test program.
class ReturnsNaN final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit ReturnsNaN(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_returns_nan", "test", "returns NaN after 1 s", control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& in) override {
    const double v = in.t_s < 1.0 ? 0.05 : std::numeric_limits<double>::quiet_NaN();
    return {control::Command::velocity({v, 0.0}), {}, {}};
  }
};

class Throws final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit Throws(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_throws", "test", "throws", control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& /*in*/) override {
    throw std::runtime_error("division by zero in my estimator");
  }
};

// Broadcasts its id and counts what it hears: checks messages flow through the simulator.
class Chatter final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit Chatter(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_chatter", "test", "chatter", control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& in) override {
    heard_ += in.inbox.size();
    control::ControlOutput out;
    out.command = control::Command::velocity({0.0, 0.0});
    out.outbox.push_back({std::nullopt, 1, {static_cast<double>(in.self.value)}});
    out.diagnostics.push_back({"heard", static_cast<double>(heard_)});
    return out;
  }

 private:
  std::size_t heard_ = 0;
};

}  // namespace morepucks::test_controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::test_controllers::ReturnsNaN);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::test_controllers::Throws);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::test_controllers::Chatter);

namespace morepucks::sim {
namespace {

TEST(Simulator, SameSeedSameTrajectoryBitForBit) {
  const std::string text = test::readFile(test::sourcePath("config/scenarios/rendezvous.json"));
  auto run = [&](std::uint64_t seed) {
    Scenario s = parseScenario(text, "r", seed);
    s.noise.process_position_m_sqrt_s = 0.001;
    s.noise.measurement_position_m = 0.001;
    s.stop_spread_below_m.reset();
    Simulator sim(s);
    sim.runUntil(5.0);
    std::vector<Pose2D> out;
    for (const auto& r : sim.robots()) {
      out.push_back(r.body.pose());
    }
    return out;
  };
  const auto a = run(9);
  const auto b = run(9);
  const auto c = run(10);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]);  // exact equality, not near
  }
  EXPECT_FALSE(a[0] == c[0]);
}

TEST(Simulator, ControlRunsAtTheControlPeriod) {
  Scenario s = parseScenario(
      R"({"duration_s": 2, "dt_s": 0.001, "control_period_s": 0.05,
          "defaults": {"controller": {"name": "stop"}}, "robots": [{"id": 1, "pose": [1, 1, 0]}]})",
      "t");
  Simulator sim(s);
  sim.runUntil(2.0);
  EXPECT_EQ(sim.steps(), 2000U);
  EXPECT_EQ(sim.controlSteps(), 40U);
  EXPECT_TRUE(sim.finished());
}

TEST(Simulator, NonFiniteCommandStopsOnlyThatRobot) {
  Scenario s = parseScenario(
      R"({"duration_s": 3, "collisions": false, "robots": [
            {"id": 1, "pose": [0.5, 0.5, 0], "controller": {"name": "test_returns_nan"}},
            {"id": 2, "pose": [0.5, 1.0, 0], "controller": {"name": "constant_wheel_speeds"}}]})",
      "t");
  Simulator sim(s);
  sim.runUntil(1.5);
  const auto events = sim.takeEvents();
  ASSERT_EQ(events.size(), 1U);
  EXPECT_EQ(events[0].robot, RobotId{1});
  EXPECT_EQ(events[0].kind, EventKind::non_finite_command);
  EXPECT_NEAR(toSeconds(events[0].stamp), 1.0, 1e-9);
  EXPECT_TRUE(sim.robots()[0].halted);
  const double x_at_halt = sim.robots()[0].body.pose().x_m;
  sim.runUntil(3.0);
  EXPECT_DOUBLE_EQ(sim.robots()[0].body.pose().x_m, x_at_halt) << "a halted robot stays stopped";
  EXPECT_FALSE(sim.robots()[1].halted);
  EXPECT_GT(sim.robots()[1].body.pose().x_m, 0.57) << "the other robot carries on (200 steps/s for 3 s)";
}

TEST(Simulator, ThrowingControllerIsReportedWithItsMessage) {
  Scenario s = parseScenario(
      R"({"duration_s": 1, "defaults": {"controller": {"name": "test_throws"}}, "robots": [{"id": 4, "pose": [1, 1, 0]}]})",
      "t");
  Simulator sim(s);
  sim.step();
  const auto events = sim.takeEvents();
  ASSERT_EQ(events.size(), 1U);
  EXPECT_EQ(events[0].kind, EventKind::controller_error);
  EXPECT_NE(events[0].message.find("division by zero in my estimator"), std::string::npos);
}

TEST(Simulator, MessagesReachNeighboursInRangeOnly) {
  Scenario s = parseScenario(
      R"({"duration_s": 1, "collisions": false, "channel": {"sensing_range_m": 0.5},
          "defaults": {"controller": {"name": "test_chatter"}},
          "robots": [{"id": 1, "pose": [0.2, 0.2, 0]}, {"id": 2, "pose": [0.5, 0.2, 0]}, {"id": 3, "pose": [1.5, 1.2, 0]}]})",
      "t");
  Simulator sim(s);
  sim.runUntil(1.0);  // 20 control steps
  auto heard = [&](std::size_t i) { return sim.robots()[i].diagnostics.at(0).value; };
  EXPECT_EQ(heard(0), 19.0);  // one message per step from robot 2, from the second step on
  EXPECT_EQ(heard(1), 19.0);
  EXPECT_EQ(heard(2), 0.0);
}

TEST(Simulator, CollisionsKeepBodiesApartAndInsideTheArena) {
  Scenario s = parseScenario(
      R"({"duration_s": 20, "defaults": {"controller": {"name": "go_to_goal", "params": {"goal_x_m": 1.0, "goal_y_m": 0.75}}},
          "random_start": {"count": 6, "min_separation_m": 0.2}})",
      "t");
  Simulator sim(s);
  sim.runUntil(20.0);
  EXPECT_GE(sim.minimumDistance(), 2 * 0.035 - 1e-3);
  for (const auto& r : sim.robots()) {
    EXPECT_TRUE(s.arena.inside(r.body.pose().position(), 0.035 - 1e-9));
  }
}

}  // namespace
}  // namespace morepucks::sim
