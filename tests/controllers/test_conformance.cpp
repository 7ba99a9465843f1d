// SPDX-License-Identifier: GPL-3.0-or-later
// One suite for every registered controller: builds with defaults, gives finite and bounded output on
// random worlds, is deterministic, and rejects bad parameters.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "morepucks/control/feedback_linearization.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

#include "support/test_support.hpp"

namespace morepucks::control {
namespace {

TEST(Registry, EveryShippedControllerIsRegistered) {
  const auto names = ControllerRegistry::instance().names();
  for (const char* expected : {"stop", "constant_wheel_speeds", "go_to_goal", "consensus_rendezvous",
                               "consensus_formation", "polygon_apf", "weighted_graph_formation", "apf_formation",
                               "connectivity_maintenance", "connectivity_lagrangian", "curve_tracking"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected << " was dropped";
  }
}

struct World {
  std::vector<RobotId> group;
  std::vector<Pose2D> poses;
};

World randomWorld(std::mt19937_64& rng, std::size_t n) {
  std::uniform_real_distribution<double> ux(0.05, 1.95);
  std::uniform_real_distribution<double> uy(0.05, 1.45);
  std::uniform_real_distribution<double> ut(-kPi, kPi);
  World w;
  for (std::size_t i = 0; i < n; ++i) {
    w.group.push_back(RobotId{static_cast<int>(i + 1)});
    w.poses.push_back({ux(rng), uy(rng), ut(rng)});
  }
  return w;
}

ControlInput inputFor(const World& w, std::size_t i, std::uint64_t step, const Arena& arena, double range) {
  ControlInput in;
  in.self = w.group[i];
  in.step = step;
  in.t_s = 0.05 * static_cast<double>(step);
  in.dt_s = 0.05;
  in.pose = w.poses[i];
  in.arena = &arena;
  in.group_size = w.group.size();
  for (std::size_t j = 0; j < w.group.size(); ++j) {
    const double d = distance(w.poses[i].position(), w.poses[j].position());
    if (j != i && d <= range) {
      in.neighbours.push_back({w.group[j], w.poses[j], {}, 0.0, d});
    }
  }
  return in;
}

/// The models a controller is checked on: every one that accepts its output kind, with limits a
/// researcher would configure (a unit-mass double integrator or Lagrangian body takes the thesis's
/// gains, up to 1000 m/s² and 1000 N).
std::vector<ModelConfig> modelsFor(CommandKind output) {
  std::vector<ModelConfig> out;
  for (ModelKind kind :
       {ModelKind::single_integrator, ModelKind::double_integrator, ModelKind::lagrangian, ModelKind::epuck}) {
    if (accepts(kind, output)) {
      ModelConfig m;
      m.kind = kind;
      m.max_accel_m_s2 = kind == ModelKind::epuck || kind == ModelKind::single_integrator ? 1.0 : 1000.0;
      m.max_force_n = 1000.0;
      out.push_back(m);
    }
  }
  return out;
}

/// Commands beyond ten times what the model can do are a bug, not a gain.
bool bounded(const Command& c, const ModelConfig& model) {
  const EpuckGeometry g;
  switch (c.kind) {
    case CommandKind::velocity: return norm(c.planar) <= 1.0;
    case CommandKind::acceleration: return norm(c.planar) <= 10.0 * std::max(1.0, model.max_accel_m_s2);
    case CommandKind::force: return norm(c.planar) <= 10.0 * model.max_force_n;
    case CommandKind::unicycle: return std::abs(c.v_m_s) <= 1.0 && std::abs(c.omega_rad_s) <= 100.0;
    case CommandKind::wheel_speeds:
      return std::abs(c.left_steps_s) <= g.max_speed_steps_s && std::abs(c.right_steps_s) <= g.max_speed_steps_s;
  }
  return false;
}

class EveryController : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryController, FiniteBoundedDeterministicOnRandomWorlds) {
  const auto& registry = ControllerRegistry::instance();
  const ControllerInfo* info = registry.find(GetParam());
  ASSERT_NE(info, nullptr);
  const ParamSet params = registry.resolve(info->name, {});
  const Arena arena;
  const auto models = modelsFor(info->output);
  ASSERT_FALSE(models.empty()) << "no model accepts " << toString(info->output);
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    const ModelConfig& model = models[static_cast<std::size_t>(trial) % models.size()];
    const std::size_t n = 1 + static_cast<std::size_t>(trial % 12);
    const World w = randomWorld(rng, n);
    std::vector<std::unique_ptr<ControlFunction>> a;
    std::vector<std::unique_ptr<ControlFunction>> b;
    for (std::size_t i = 0; i < n; ++i) {
      a.push_back(registry.create(info->name, params));
      b.push_back(registry.create(info->name, params));
      const ResetContext ctx{w.group[i], w.group, w.poses[i], &arena, 7};
      a.back()->reset(ctx);
      b.back()->reset(ctx);
    }
    for (std::uint64_t step = 0; step < 5; ++step) {
      for (std::size_t i = 0; i < n; ++i) {
        ControlInput in = inputFor(w, i, step, arena, 0.8);
        in.model = &model;
        in.lookahead_m = model.controlledPointOffset_m();
        in.sensing_range_m = 0.8;
        in.active = w.group;
        const ControlOutput oa = a[i]->step(in);
        const ControlOutput ob = b[i]->step(in);
        EXPECT_EQ(oa.command.kind, info->output) << "declared output kind differs";
        EXPECT_TRUE(oa.command.isFinite()) << info->name << " trial " << trial;
        EXPECT_TRUE(bounded(oa.command, model)) << info->name << " trial " << trial << " on " << toString(model.kind);
        EXPECT_LE(oa.outbox.size(), kMaxMessagesPerStep);
        for (const auto& m : oa.outbox) {
          EXPECT_LE(m.data.size(), kMaxMessageValues);
        }
        EXPECT_EQ(oa.command.planar, ob.command.planar) << "not deterministic";
        EXPECT_EQ(oa.command.left_steps_s, ob.command.left_steps_s) << "not deterministic";
        EXPECT_EQ(oa.command.right_steps_s, ob.command.right_steps_s) << "not deterministic";
      }
    }
  }
}

TEST_P(EveryController, RejectsUnknownAndOutOfRangeParameters) {
  const auto& registry = ControllerRegistry::instance();
  const ControllerInfo* info = registry.find(GetParam());
  ASSERT_NE(info, nullptr);
  MOREPUCKS_EXPECT_THROW_WITH(registry.resolve(info->name, {{"no_such_parameter", 1.0}}), ParameterError,
                              "unknown parameter \"no_such_parameter\"");
  for (const auto& spec : info->params) {
    if (spec.type == control::ParamType::real && std::isfinite(spec.max)) {
      MOREPUCKS_EXPECT_THROW_WITH(registry.resolve(info->name, {{spec.name, spec.max + 1.0}}), ParameterError,
                                  "is outside");
    }
    if (spec.type == control::ParamType::real) {
      MOREPUCKS_EXPECT_THROW_WITH(registry.resolve(info->name, {{spec.name, std::string("x")}}), ParameterError,
                                  "expected a real number");
    }
  }
}

std::string nameOf(const ::testing::TestParamInfo<std::string>& info) {
  return info.param;
}

INSTANTIATE_TEST_SUITE_P(Registered, EveryController, ::testing::ValuesIn(ControllerRegistry::instance().names()),
                         nameOf);

}  // namespace
}  // namespace morepucks::control
