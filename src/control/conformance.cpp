// SPDX-License-Identifier: GPL-3.0-or-later
// The controller conformance suite (random worlds, declared output, determinism, parameter checks).
#include "morepucks/control/conformance.hpp"

#include <cmath>
#include <random>

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/epuck.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::control {

namespace {

constexpr double kRange_m = 0.8;
constexpr std::size_t kMaxProblems = 10;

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

ControlInput inputFor(const World& w, std::size_t i, std::uint64_t step, const Arena& arena, const ModelConfig& model) {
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
    if (j != i && d <= kRange_m) {
      in.neighbours.push_back({w.group[j], w.poses[j], {}, 0.0, d});
    }
  }
  in.model = &model;
  in.lookahead_m = model.controlledPointOffset_m();
  in.sensing_range_m = kRange_m;
  in.active = w.group;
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

bool sameCommand(const Command& a, const Command& b) {
  return a.kind == b.kind && a.planar == b.planar && a.v_m_s == b.v_m_s && a.omega_rad_s == b.omega_rad_s &&
         a.left_steps_s == b.left_steps_s && a.right_steps_s == b.right_steps_s;
}

/// The problems of one output; `where` names the trial, step and model.
void checkOutput(const ControlOutput& a, const ControlOutput& b, const ControllerInfo& info, const ModelConfig& model,
                 const std::string& where, std::vector<std::string>& problems) {
  const auto report = [&](const std::string& what) { problems.push_back(fmt::format("{}: {}", where, what)); };
  if (a.command.kind != info.output) {
    report(fmt::format("returned a {} command, declared {}", toString(a.command.kind), toString(info.output)));
  }
  if (!a.command.isFinite()) {
    report("command is not finite");
  } else if (!bounded(a.command, model)) {
    report("command is beyond ten times what the model can do");
  }
  if (a.outbox.size() > kMaxMessagesPerStep) {
    report(fmt::format("sent {} messages (at most {})", a.outbox.size(), kMaxMessagesPerStep));
  }
  for (const auto& m : a.outbox) {
    if (m.data.size() > kMaxMessageValues) {
      report(fmt::format("sent a message of {} numbers (at most {})", m.data.size(), kMaxMessageValues));
    }
  }
  if (!sameCommand(a.command, b.command)) {
    report("not deterministic: two instances given the same input disagree");
  }
}

/// One random world: `n` robots run 5 steps, each robot twice.
void runTrial(const ControllerRegistry& registry, const ControllerInfo& info, const ParamSet& params,
              const ModelConfig& model, const World& w, int trial, std::vector<std::string>& problems) {
  const Arena arena;
  const std::size_t n = w.group.size();
  std::vector<std::unique_ptr<ControlFunction>> a;
  std::vector<std::unique_ptr<ControlFunction>> b;
  for (std::size_t i = 0; i < n; ++i) {
    a.push_back(registry.create(info.name, params));
    b.push_back(registry.create(info.name, params));
    const ResetContext ctx{w.group[i], w.group, w.poses[i], &arena, 7};
    a.back()->reset(ctx);
    b.back()->reset(ctx);
  }
  for (std::uint64_t step = 0; step < 5; ++step) {
    for (std::size_t i = 0; i < n && problems.size() < kMaxProblems; ++i) {
      const ControlInput in = inputFor(w, i, step, arena, model);
      const std::string where =
          fmt::format("trial {} ({} robots, {} model), step {}, robot {}", trial, n, toString(model.kind), step, i + 1);
      checkOutput(a[i]->step(in), b[i]->step(in), info, model, where, problems);
    }
  }
}

}  // namespace

std::vector<std::string> checkBehaviour(const std::string& name, const ControllerRegistry& registry) {
  const ControllerInfo* info = registry.find(name);
  if (info == nullptr) {
    throw Error(fmt::format("unknown controller \"{}\"", name));
  }
  std::vector<std::string> problems;
  const auto models = modelsFor(info->output);
  if (models.empty()) {
    return {fmt::format("no robot model accepts its output kind {}", toString(info->output))};
  }
  const ParamSet params = registry.resolve(name, {});
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 20 && problems.size() < kMaxProblems; ++trial) {
    const ModelConfig& model = models[static_cast<std::size_t>(trial) % models.size()];
    const World w = randomWorld(rng, 1 + static_cast<std::size_t>(trial % 12));
    try {
      runTrial(registry, *info, params, model, w, trial, problems);
    } catch (const std::exception& e) {
      problems.push_back(fmt::format("trial {}: threw: {}", trial, e.what()));
    } catch (...) {
      problems.push_back(fmt::format("trial {}: threw a non-standard exception", trial));
    }
  }
  return problems;
}

std::vector<std::string> checkParameterChecks(const std::string& name, const ControllerRegistry& registry) {
  const ControllerInfo* info = registry.find(name);
  if (info == nullptr) {
    throw Error(fmt::format("unknown controller \"{}\"", name));
  }
  std::vector<std::string> problems;
  const auto refuses = [&](const std::map<std::string, ParamValue>& given, const std::string& what) {
    try {
      (void)registry.resolve(name, given);
      problems.push_back(fmt::format("accepts {}", what));
    } catch (const ParameterError&) {
    }
  };
  refuses({{"no_such_parameter", 1.0}}, "an unknown parameter \"no_such_parameter\"");
  for (const auto& spec : info->params) {
    if (spec.type == ParamType::real && std::isfinite(spec.max)) {
      refuses({{spec.name, spec.max + 1.0}}, fmt::format("\"{}\" beyond its maximum {}", spec.name, spec.max));
    }
    if (spec.type == ParamType::real) {
      refuses({{spec.name, std::string("x")}}, fmt::format("text for the real \"{}\"", spec.name));
    }
  }
  return problems;
}

std::vector<std::string> checkConformance(const std::string& name, const ControllerRegistry& registry) {
  auto problems = checkParameterChecks(name, registry);
  for (auto& p : checkBehaviour(name, registry)) {
    problems.push_back(std::move(p));
  }
  return problems;
}

}  // namespace morepucks::control
