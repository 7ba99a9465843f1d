// SPDX-License-Identifier: GPL-3.0-or-later
// "One control step": the poses the simulator measured, fed to the experiment control loop, give
// the same commands, actuations, messages and diagnostics, tick for tick, for every command kind on
// every model that accepts it (and the same refusal where it does not).
#include <cmath>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "app_test_util.hpp"

namespace morepucks::one_step_test {

/// Returns a command of the kind its parameter names, from everything it perceives: own pose and
/// velocity, the controlled point's velocity, neighbours, the inbox, the active ids; sends a
/// message and reports diagnostics, so every output path is compared.
class KindProbe final : public control::ControlFunction {
 public:
  struct Params {
    int kind;
    void fields(control::ParamFields& f) {
      f.integer(kind, "kind", 0, 0, 4, "0 velocity, 1 acceleration, 2 unicycle, 3 wheels, 4 force");
    }
  };
  explicit KindProbe(const Params& p) : kind_(p.kind) {}
  static control::ControllerDescription describe() {
    return {"test_kind_probe", "test", "returns the command kind its parameter names, computed from all it perceives",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }
  control::ControlOutput step(const control::ControlInput& in) override {
    Vec2 pull;
    for (const auto& n : in.neighbours) {
      pull += (in.controlledPoint(n.pose) - in.controlledPoint()) + n.velocity.linear() * 0.2;
    }
    double heard = 0.0;
    for (const auto& m : in.inbox) {
      heard += m.data.empty() ? 0.0 : m.data[0];
    }
    const Vec2 u =
        pull * 0.3 - in.point_velocity * 0.1 + Vec2{0.01 * heard, 0.002 * static_cast<double>(in.active.size())};
    control::ControlOutput out;
    switch (kind_) {
      case 0: out.command = control::Command::velocity(u * 0.5); break;
      case 1: out.command = control::Command::acceleration(u * 3.0 - in.velocity.linear()); break;
      case 2: out.command = control::Command::unicycle(0.5 * norm(u), 2.0 * u.y - 0.3 * in.velocity.omega_rad_s); break;
      case 3: out.command = control::Command::wheels(3000.0 * u.x + 200.0, 3000.0 * u.y - 100.0); break;
      default: out.command = control::Command::force(u * 4.0); break;
    }
    out.outbox.push_back({std::nullopt, 7, {in.pose.x_m, static_cast<double>(in.step)}});
    out.diagnostics.push_back({"pull", norm(pull)});
    return out;
  }

 private:
  int kind_;
};

}  // namespace morepucks::one_step_test
MOREPUCKS_REGISTER_CONTROLLER(morepucks::one_step_test::KindProbe);

namespace morepucks::app {
namespace {

const char* kKinds[] = {"velocity", "acceleration", "unicycle", "wheel_speeds", "force"};
const char* kModels[] = {"single_integrator", "double_integrator", "lagrangian", "epuck"};

sim::Scenario scenarioFor(const std::string& model, int kind) {
  const std::string text = R"({"name": "one-step", "duration_s": 4, "dt_s": 0.001, "control_period_s": 0.05,
    "seed": 5, "noise": {"measurement_position_m": 0.002, "measurement_theta_rad": 0.01},
    "channel": {"sensing_range_m": 0.6, "communication_range_m": 0.5, "delay_s": 0.1},
    "defaults": {"model": {"type": ")" +
                           model + R"(", "max_speed_m_s": 0.2, "max_accel_m_s2": 2, "damping_1_s": 0.5},
                 "controller": {"name": "test_kind_probe", "params": {"kind": )" +
                           std::to_string(kind) + R"(}}},
    "robots": [{"id": 1, "pose": [0.8, 0.6, 0.3]}, {"id": 2, "pose": [1.2, 0.7, 2.0]},
               {"id": 3, "pose": [1.0, 0.95, -1.5]}, {"id": 4, "pose": [0.95, 0.5, 3.0]}]})";
  return sim::parseScenario(text, "one-step.json");
}

/// The experiment that runs the same robots, controllers, models and channel on "hardware".
Experiment experimentFor(const sim::Scenario& s) {
  Experiment e = test::simExperiment(
      R"([{"id": 1, "initial_pose": [0.8, 0.6, 0.3], "controller": {"name": "stop"}},
          {"id": 2, "initial_pose": [1.2, 0.7, 2.0], "controller": {"name": "stop"}},
          {"id": 3, "initial_pose": [1.0, 0.95, -1.5], "controller": {"name": "stop"}},
          {"id": 4, "initial_pose": [0.95, 0.5, 3.0], "controller": {"name": "stop"}}])");
  e.control_rate_hz = 1.0 / s.control_period_s;
  e.channel = s.channel;
  e.simulation.seed = s.seed;
  e.safety.arena_margin_m = 0.0;
  e.safety.max_pose_age_s = 1.0;
  e.safety_filter = s.safety_filter;  // the scenario's (off): experiments turn it on by default
  for (std::size_t i = 0; i < e.robots.size(); ++i) {
    e.robots[i].controller = s.robots[i].controller;
    e.robots[i].params = s.robots[i].params;
    e.robots[i].model = s.robots[i].model;
  }
  return e;
}

struct Compared {
  int ticks = 0;
  int refused = 0;
};

Compared runBoth(const std::string& model, int kind) {
  const sim::Scenario s = scenarioFor(model, kind);
  sim::Simulator sim(s);
  ControlLoop loop(experimentFor(s));
  Compared c;
  while (!sim.finished()) {
    const bool tick = sim.controlTickDue();
    sim.step();
    if (!tick) {
      continue;
    }
    WorldSnapshot snap;
    snap.stamp = *sim.lastTickStamp();
    snap.sequence = static_cast<std::uint64_t>(c.ticks);
    snap.robots = sim.lastMeasured();
    const auto result = loop.process(snap, {});
    EXPECT_TRUE(result.has_value()) << "the loop skipped a tick at " << toSeconds(snap.stamp);
    if (!result) {
      return c;
    }
    EXPECT_EQ(result->commands.size(), sim.robots().size());
    for (std::size_t i = 0; i < sim.robots().size() && i < result->commands.size(); ++i) {
      const auto& r = sim.robots()[i];
      const auto& h = result->commands[i];
      const std::string where = model + "/" + kKinds[kind] + " robot " + std::to_string(r.spec.id.value) +
                                " t=" + std::to_string(toSeconds(snap.stamp));
      if (r.halted) {
        EXPECT_NE(h.gate, GateReason::none) << where;
        c.refused += 1;
        continue;
      }
      EXPECT_EQ(h.gate, GateReason::none) << where;
      EXPECT_EQ(h.command.kind, r.last_command.kind) << where;
      EXPECT_EQ(h.command.planar, r.last_command.planar) << where;
      EXPECT_EQ(h.command.v_m_s, r.last_command.v_m_s) << where;
      EXPECT_EQ(h.command.omega_rad_s, r.last_command.omega_rad_s) << where;
      EXPECT_EQ(h.command.left_steps_s, r.last_command.left_steps_s) << where;
      EXPECT_EQ(h.command.right_steps_s, r.last_command.right_steps_s) << where;
      EXPECT_TRUE(h.actuation == r.last_actuation) << where;
      EXPECT_EQ(h.diagnostics.size(), r.diagnostics.size()) << where;
      if (h.diagnostics.size() == 1 && r.diagnostics.size() == 1) {
        EXPECT_EQ(h.diagnostics[0].value, r.diagnostics[0].value) << where;
      }
    }
    ++c.ticks;
  }
  return c;
}

class OneControlStep : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(OneControlStep, SimulatorAndExperimentLoopAgreeTickForTick) {
  const std::string model = kModels[std::get<0>(GetParam())];
  const int kind = std::get<1>(GetParam());
  const auto model_kind =
      sim::parseScenario(std::string(R"({"defaults": {"model": {"type": ")") + model +
                             R"("}, "controller": {"name": "stop"}}, "robots": [{"id": 1, "pose": [1, 1, 0]}]})",
                         "m.json")
          .robots[0]
          .model.kind;
  const bool accepted = control::accepts(model_kind, static_cast<control::CommandKind>(kind));
  const Compared c = runBoth(model, kind);
  EXPECT_EQ(c.ticks, 80);
  if (accepted) {
    EXPECT_EQ(c.refused, 0) << "a kind the model accepts was refused";
  } else {
    EXPECT_EQ(c.refused, 4 * 80) << "every robot is stopped at its first step and stays stopped";
  }
}

std::string caseName(const ::testing::TestParamInfo<std::tuple<int, int>>& info) {
  return std::string(kModels[std::get<0>(info.param)]) + "_" + kKinds[std::get<1>(info.param)];
}

INSTANTIATE_TEST_SUITE_P(EveryModelEveryKind, OneControlStep,
                         ::testing::Combine(::testing::Range(0, 4), ::testing::Range(0, 5)), caseName);

}  // namespace
}  // namespace morepucks::app
