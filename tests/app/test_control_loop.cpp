// SPDX-License-Identifier: GPL-3.0-or-later
// The control loop and its safety gate, driven by hand-made snapshots.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

#include "app_test_util.hpp"

namespace morepucks::app_test_controllers {
class NanAfterTwo final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit NanAfterTwo(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_app_nan", "test", "NaN from the third step", control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& in) override {
    return {control::Command::velocity({in.step >= 2 ? std::nan("") : 0.05, 0.0}), {}, {}};
  }
};
class Thrower final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit Thrower(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_app_throw", "test", "throws", control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& /*in*/) override {
    throw std::runtime_error("singular matrix");
  }
};
class ThrowsAnInt final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit ThrowsAnInt(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_app_throw_int", "test", "throws an int", control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& /*in*/) override { throw 42; }
};
class NanMessage final : public control::ControlFunction {
 public:
  using Params = control::NoParams;
  explicit NanMessage(const Params& /*p*/) {}
  static control::ControllerDescription describe() {
    return {"test_app_nan_message", "test", "sends NaN in a message", control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& /*in*/) override {
    control::ControlOutput out{control::Command::velocity({0.05, 0.0}), {}, {}};
    out.outbox.push_back({std::nullopt, 1, {1.0, std::nan("")}});
    return out;
  }
};
/// Counts its steps since reset (a stand-in for an estimator's state) and looks up a curve by name.
class CountsSteps final : public control::ControlFunction {
 public:
  struct Params {
    std::string curve;
    void fields(control::ParamFields& f) {
      f.text(curve, "curve", "track", {}, "a closed curve of the experiment's geometry");
    }
  };
  explicit CountsSteps(const Params& p) : curve_name_(p.curve) {}
  static control::ControllerDescription describe() {
    return {"test_app_counts_steps", "test", "counts its steps; needs the curve its parameter names",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }
  void reset(const control::ResetContext& ctx) override {
    length_m_ =
        ctx.geometry->curve(curve_name_, "controller \"test_app_counts_steps\": parameter \"curve\"").length_m();
    steps_ = 0;
  }
  control::ControlOutput step(const control::ControlInput& in) override {
    ++steps_;
    return {control::Command::velocity({0.0, 0.0}),
            {},
            {{"steps", static_cast<double>(steps_)},
             {"active", static_cast<double>(in.active.size())},
             {"curve_length_m", length_m_}}};
  }

 private:
  std::string curve_name_;
  double length_m_ = 0.0;
  int steps_ = 0;
};
}  // namespace morepucks::app_test_controllers
MOREPUCKS_REGISTER_CONTROLLER(morepucks::app_test_controllers::CountsSteps);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::app_test_controllers::NanAfterTwo);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::app_test_controllers::Thrower);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::app_test_controllers::ThrowsAnInt);
MOREPUCKS_REGISTER_CONTROLLER(morepucks::app_test_controllers::NanMessage);

namespace morepucks::app {
namespace {

const char* kTwoRobots = R"([
  {"id": 1, "initial_pose": [0.5, 0.5, 0], "controller": {"name": "go_to_goal", "params": {"goal_x_m": 1.5, "goal_y_m": 0.5}}},
  {"id": 2, "initial_pose": [1.0, 1.0, 0], "controller": {"name": "constant_wheel_speeds"}}])";

WorldSnapshot snap(double t, std::uint64_t seq, std::vector<RobotObservation> robots) {
  WorldSnapshot s;
  s.stamp = fromSeconds(t);
  s.sequence = seq;
  s.robots = std::move(robots);
  return s;
}

RobotObservation seen(int id, double x, double y, double age = 0.0) {
  return {RobotId{id}, {x, y, 0.0}, {}, true, age};
}

const RobotCommand& commandFor(const TickResult& t, int id) {
  for (const auto& c : t.commands) {
    if (c.id.value == id) {
      return c;
    }
  }
  throw std::runtime_error("no command");
}

TEST(ControlLoop, TicksAtTheControlRateOnTheFramesThatArrive) {
  ControlLoop loop(test::simExperiment(kTwoRobots, R"("control": {"rate_hz": 20})"));
  int ticks = 0;
  for (int k = 0; k < 300; ++k) {  // 10 s at 30 fps
    if (loop.process(snap(k / 30.0, static_cast<std::uint64_t>(k), {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {})) {
      ++ticks;
    }
  }
  EXPECT_NEAR(ticks, 200, 1);
}

TEST(ControlLoop, PassesCommandsThroughFeedbackLinearisation) {
  ControlLoop loop(test::simExperiment(kTwoRobots));
  const auto t = loop.process(snap(0.0, 0, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  ASSERT_TRUE(t);
  const auto& c1 = commandFor(*t, 1);
  EXPECT_EQ(c1.gate, GateReason::none);
  EXPECT_EQ(c1.command.kind, control::CommandKind::velocity);
  EXPECT_GT(c1.wheels.left_steps_s, 0.0);  // goal straight ahead: both wheels forward, equal
  EXPECT_NEAR(c1.wheels.left_steps_s, c1.wheels.right_steps_s, 1e-9);
  EXPECT_NEAR(commandFor(*t, 2).wheels.left_steps_s, 200.0, 1e-9);
  // the forward speed the plots show, from the e-puck's wheel: 41 mm diameter, 1000 steps a turn
  const double metres_per_step = std::acos(-1.0) * 0.041 / 1000.0;
  EXPECT_NEAR(c1.forward_m_s, c1.wheels.left_steps_s * metres_per_step, 1e-12);
  EXPECT_GT(c1.forward_m_s, 0.0);
}

TEST(ControlLoop, ReportsTheWeightedAlgebraicConnectivityOfTheSensingGraph) {
  const char* three = R"([
    {"id": 1, "initial_pose": [0.5, 0.5, 0], "controller": {"name": "stop"}},
    {"id": 2, "initial_pose": [0.8, 0.5, 0], "controller": {"name": "stop"}},
    {"id": 3, "initial_pose": [1.1, 0.5, 0], "controller": {"name": "stop"}}])";
  ControlLoop loop(test::simExperiment(three, R"("channel": {"sensing_range_m": 0.4}, "control": {"rate_hz": 20})"));
  // Chapter 4's weight with the default threshold 0.1 at R = 0.4 m: w(d) = 10^(-d²/R²).
  const auto w = [](double d) { return std::pow(10.0, -d * d / (0.4 * 0.4)); };
  // A path 1-2-3 with equal weights w: Laplacian eigenvalues 0, w, 3w.
  auto t = loop.process(snap(0.0, 0, {seen(1, 0.5, 0.5), seen(2, 0.8, 0.5), seen(3, 1.1, 0.5)}), {});
  ASSERT_TRUE(t && t->lambda2_true);
  EXPECT_NEAR(*t->lambda2_true, w(0.3), 1e-9);
  EXPECT_EQ(t->components, 1);
  // A triangle with weights a, b, c: lambda_2 = a + b + c - sqrt(a² + b² + c² - ab - bc - ca).
  t = loop.process(snap(0.1, 3, {seen(1, 0.5, 0.5), seen(2, 0.6, 0.5), seen(3, 0.7, 0.5)}), {});
  ASSERT_TRUE(t && t->lambda2_true);
  const double a = w(0.1), b = w(0.1), c = w(0.2);
  EXPECT_NEAR(*t->lambda2_true, a + b + c - std::sqrt(a * a + b * b + c * c - a * b - b * c - c * a), 1e-9);
  // Robot 3 out of range: disconnected, lambda_2 = 0, two components.
  t = loop.process(snap(0.2, 6, {seen(1, 0.5, 0.5), seen(2, 0.6, 0.5), seen(3, 1.5, 0.5)}), {});
  ASSERT_TRUE(t && t->lambda2_true);
  EXPECT_NEAR(*t->lambda2_true, 0.0, 1e-9);
  EXPECT_EQ(t->components, 2);
  // Only one robot seen: no graph to speak of.
  RobotObservation hidden = seen(2, 0.6, 0.5);
  hidden.visible = false;
  RobotObservation hidden3 = seen(3, 0.7, 0.5);
  hidden3.visible = false;
  t = loop.process(snap(0.3, 9, {seen(1, 0.5, 0.5), hidden, hidden3}), {});
  ASSERT_TRUE(t);
  EXPECT_FALSE(t->lambda2_true);
}

TEST(ControlLoop, GateStopsInvisibleAndStaleRobotsAndResumes) {
  ControlLoop loop(test::simExperiment(kTwoRobots, R"("safety": {"max_pose_age_s": 0.2})"));
  auto t = loop.process(snap(0.0, 0, {seen(2, 1, 1)}), {});  // robot 1 not in the snapshot
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::not_visible);
  EXPECT_EQ(commandFor(*t, 1).wheels.left_steps_s, 0.0);
  EXPECT_EQ(commandFor(*t, 2).gate, GateReason::none);
  RobotObservation hidden = seen(1, 0.5, 0.5);
  hidden.visible = false;
  t = loop.process(snap(0.1, 1, {hidden, seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::not_visible);
  t = loop.process(snap(0.2, 2, {seen(1, 0.5, 0.5, 0.35), seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::stale_pose);
  t = loop.process(snap(0.3, 3, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::none);
  const auto events = loop.takeEvents();
  ASSERT_EQ(events.size(), 3U);  // stop (not visible), stop (stale), clear
  EXPECT_EQ(events[0].kind, EventKind::safety_stop);
  EXPECT_NE(events[1].message.find("stale_pose (pose 350 ms old)"), std::string::npos) << events[1].message;
  EXPECT_EQ(events[2].kind, EventKind::safety_clear);
}

TEST(ControlLoop, GateStopsRobotsWhoseLinkIsDownOrDegraded) {
  ControlLoop loop(test::simExperiment(kTwoRobots));
  auto t = loop.process(snap(0.0, 0, {seen(1, 0.5, 0.5), seen(2, 1, 1)}),
                        {{RobotId{1}, LinkHealth::down}, {RobotId{2}, LinkHealth::ready}});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::link_down);
  EXPECT_EQ(commandFor(*t, 2).gate, GateReason::none);
  t = loop.process(snap(0.1, 1, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {{RobotId{1}, LinkHealth::degraded}});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::link_down);
  ControlLoop lenient(test::simExperiment(kTwoRobots, R"("safety": {"stop_on_degraded_link": false})"));
  t = lenient.process(snap(0.0, 0, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {{RobotId{1}, LinkHealth::degraded}});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::none);
}

TEST(ControlLoop, LeavingTheArenaMarginLatches) {
  ControlLoop loop(test::simExperiment(kTwoRobots, R"("safety": {"arena_margin_m": 0.05})"));
  auto t = loop.process(snap(0.0, 0, {seen(1, 0.03, 0.5), seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::outside_arena);
  t = loop.process(snap(0.1, 1, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::outside_arena) << "stays stopped until an operator acts";
  const auto& registry = control::ControllerRegistry::instance();
  EXPECT_TRUE(loop.setController(RobotId{1}, "stop", registry.resolve("stop", {}), fromSeconds(0.15)));
  t = loop.process(snap(0.2, 2, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::none);
}

TEST(ControlLoop, NonFiniteCommandAndExceptionsStopOnlyThatRobot) {
  ControlLoop loop(test::simExperiment(R"([
    {"id": 1, "initial_pose": [0.5, 0.5, 0], "controller": {"name": "test_app_nan"}},
    {"id": 2, "initial_pose": [1.0, 1.0, 0], "controller": {"name": "test_app_throw"}},
    {"id": 3, "initial_pose": [1.5, 1.0, 0], "controller": {"name": "constant_wheel_speeds"}},
    {"id": 4, "initial_pose": [0.5, 1.0, 0], "controller": {"name": "test_app_throw_int"}},
    {"id": 5, "initial_pose": [1.0, 0.5, 0], "controller": {"name": "test_app_nan_message"}}])"));
  std::optional<TickResult> t;
  for (int k = 0; k < 4; ++k) {
    t = loop.process(snap(0.05 * k, static_cast<std::uint64_t>(k),
                          {seen(1, 0.5, 0.5), seen(2, 1, 1), seen(3, 1.5, 1), seen(4, 0.5, 1), seen(5, 1, 0.5)}),
                     {});
  }
  EXPECT_EQ(commandFor(*t, 4).gate, GateReason::controller_error) << "a throw that is not a std::exception";
  EXPECT_EQ(commandFor(*t, 5).gate, GateReason::non_finite) << "NaN in a message";
  EXPECT_EQ(commandFor(*t, 5).wheels.left_steps_s, 0.0);
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::non_finite);
  EXPECT_EQ(commandFor(*t, 1).wheels.left_steps_s, 0.0);
  EXPECT_EQ(commandFor(*t, 2).gate, GateReason::controller_error);
  EXPECT_EQ(commandFor(*t, 3).gate, GateReason::none);
  EXPECT_NEAR(commandFor(*t, 3).wheels.right_steps_s, 200.0, 1e-9);
  bool saw_throw_message = false;
  for (const auto& e : loop.takeEvents()) {
    saw_throw_message = saw_throw_message || e.message.find("singular matrix") != std::string::npos;
  }
  EXPECT_TRUE(saw_throw_message);
}

double diagnosticOf(const RobotCommand& c, const std::string& name) {
  for (const auto& d : c.diagnostics) {
    if (d.name == name) {
      return d.value;
    }
  }
  return std::nan("");
}

TEST(ControlLoop, RobotsAddedOrRemovedLeaveTheOthersStateAlone) {
  const char* robots = R"([
    {"id": 1, "initial_pose": [0.5, 0.5, 0], "controller": {"name": "test_app_counts_steps"}},
    {"id": 2, "initial_pose": [1.0, 1.0, 0], "controller": {"name": "test_app_counts_steps"}}])";
  auto e = test::simExperiment(robots,
                               R"("geometry": {"track": {"type": "circle", "center_m": [1, 0.75], "radius_m": 0.5}})");
  ControlLoop loop(e);
  for (int k = 0; k < 3; ++k) {
    loop.process(snap(0.05 * k, static_cast<std::uint64_t>(k), {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  }
  ExperimentRobot third = e.robots[1];
  third.id = RobotId{3};
  loop.addRobot(third, fromSeconds(0.15));
  auto t = loop.process(snap(0.15, 3, {seen(1, 0.5, 0.5), seen(2, 1, 1), seen(3, 1.5, 1)}), {});
  EXPECT_EQ(diagnosticOf(commandFor(*t, 1), "steps"), 4.0) << "robot 1 was not reset when robot 3 came";
  EXPECT_EQ(diagnosticOf(commandFor(*t, 3), "steps"), 1.0) << "the newcomer starts from its reset";
  EXPECT_EQ(diagnosticOf(commandFor(*t, 1), "active"), 3.0);
  EXPECT_NEAR(diagnosticOf(commandFor(*t, 3), "curve_length_m"), 2.0 * M_PI * 0.5, 1e-9) << "geometry at reset";
  ASSERT_TRUE(loop.removeRobot(RobotId{2}, fromSeconds(0.2)));
  t = loop.process(snap(0.2, 4, {seen(1, 0.5, 0.5), seen(3, 1.5, 1)}), {});
  EXPECT_EQ(diagnosticOf(commandFor(*t, 1), "steps"), 5.0) << "nor when robot 2 left";
  EXPECT_EQ(diagnosticOf(commandFor(*t, 1), "active"), 2.0);
}

TEST(ControlLoop, AParameterNamingMissingGeometryFailsWhenTheExperimentIsRead) {
  const char* robots = R"([{"id": 1, "initial_pose": [0.5, 0.5, 0],
    "controller": {"name": "test_app_counts_steps", "params": {"curve": "trak"}}}])";
  MOREPUCKS_EXPECT_THROW_WITH(
      test::simExperiment(robots,
                          R"("geometry": {"track": {"type": "circle", "center_m": [1, 0.75], "radius_m": 0.5}})"),
      ConfigError,
      "test.json: /robots/0/controller/params: controller \"test_app_counts_steps\": parameter \"curve\": no geometry "
      "named "
      "\"trak\"");
}

TEST(ControlLoop, AddAndRemoveRobotsWhileRunning) {
  auto e = test::simExperiment(kTwoRobots);
  ControlLoop loop(e);
  ExperimentRobot third = e.robots[1];
  third.id = RobotId{3};
  loop.addRobot(third, fromSeconds(1.0));
  EXPECT_THROW(loop.addRobot(third, fromSeconds(1.0)), InvalidArgument);
  auto t = loop.process(snap(1.0, 0, {seen(1, 0.5, 0.5), seen(2, 1, 1), seen(3, 1.5, 1)}), {});
  EXPECT_EQ(t->commands.size(), 3U);
  EXPECT_TRUE(loop.removeRobot(RobotId{1}, fromSeconds(1.05)));
  EXPECT_FALSE(loop.removeRobot(RobotId{1}, fromSeconds(1.05)));
  t = loop.process(snap(1.1, 1, {seen(1, 0.5, 0.5), seen(2, 1, 1), seen(3, 1.5, 1)}), {});
  ASSERT_EQ(t->commands.size(), 2U);
  EXPECT_EQ(t->commands[0].id, RobotId{2});
  const auto events = loop.takeEvents();
  ASSERT_EQ(events.size(), 2U);
  EXPECT_EQ(events[0].kind, EventKind::robot_added);
  EXPECT_EQ(events[1].kind, EventKind::robot_removed);
}

TEST(ControlLoop, HaltHoldsEveryRobot) {
  ControlLoop loop(test::simExperiment(kTwoRobots));
  loop.haltAll(true);
  auto t = loop.process(snap(0.0, 0, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  for (const auto& c : t->commands) {
    EXPECT_EQ(c.gate, GateReason::halted);
    EXPECT_EQ(c.wheels.left_steps_s, 0.0);
    EXPECT_EQ(c.wheels.right_steps_s, 0.0);
  }
  loop.haltAll(false);
  t = loop.process(snap(0.1, 1, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 2).gate, GateReason::none);
}

TEST(ControlLoop, ManualJogOverridesTheControllerButNotTheGate) {
  ControlLoop loop(test::simExperiment(kTwoRobots));
  ASSERT_TRUE(loop.setManual(RobotId{1}, control::WheelSpeeds{-150, 150}, Timestamp{0}));
  auto t = loop.process(snap(0.0, 0, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).wheels.left_steps_s, -150);
  EXPECT_EQ(commandFor(*t, 1).wheels.right_steps_s, 150);
  t = loop.process(snap(0.1, 1, {seen(2, 1, 1)}), {});
  EXPECT_EQ(commandFor(*t, 1).gate, GateReason::not_visible) << "a jogged robot is still gated";
  EXPECT_EQ(commandFor(*t, 1).wheels.left_steps_s, 0.0);
  ASSERT_TRUE(loop.setManual(RobotId{1}, std::nullopt, Timestamp{0}));
  t = loop.process(snap(0.2, 2, {seen(1, 0.5, 0.5), seen(2, 1, 1)}), {});
  EXPECT_NEAR(commandFor(*t, 1).wheels.left_steps_s, commandFor(*t, 1).wheels.right_steps_s, 1e-9)
      << "go_to_goal again";
  EXPECT_FALSE(loop.setManual(RobotId{9}, std::nullopt, Timestamp{0}));
}

}  // namespace
}  // namespace morepucks::app
