// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/scenario.hpp"

#include <random>
#include <set>

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::sim {
namespace {

ModelConfig readModel(const JsonNode& node, ModelConfig m) {
  node.expectObject({"type", "max_speed_m_s", "max_accel_m_s2", "damping_1_s", "velocity_gain_1_s", "lookahead_m",
                     "body_radius_m", "wheel_diameter_m", "axle_m", "max_speed_steps_s"});
  if (auto t = node.find("type")) {
    const std::string type = t->asChoice({"epuck", "single_integrator", "double_integrator"});
    m.kind = type == "epuck"               ? ModelKind::Epuck
             : type == "single_integrator" ? ModelKind::SingleIntegrator
                                           : ModelKind::DoubleIntegrator;
  }
  m.max_speed_m_s = node.number("max_speed_m_s", m.max_speed_m_s, 1e-4, 10.0);
  m.max_accel_m_s2 = node.number("max_accel_m_s2", m.max_accel_m_s2, 1e-4, 100.0);
  m.damping_1_s = node.number("damping_1_s", m.damping_1_s, 0.0, 1000.0);
  m.velocity_gain_1_s = node.number("velocity_gain_1_s", m.velocity_gain_1_s, 0.0, 1000.0);
  m.lookahead_m = node.number("lookahead_m", m.lookahead_m, 1e-3, 0.5);
  m.body_radius_m = node.number("body_radius_m", m.body_radius_m, 0.0, 1.0);
  m.epuck.wheel_diameter_m = node.number("wheel_diameter_m", m.epuck.wheel_diameter_m, 0.01, 0.2);
  m.epuck.axle_m = node.number("axle_m", m.epuck.axle_m, 0.01, 0.5);
  m.epuck.max_speed_steps_s = node.number("max_speed_steps_s", m.epuck.max_speed_steps_s, 1.0, 1000.0);
  m.epuck.body_radius_m = m.body_radius_m;
  return m;
}

struct ControllerChoice {
  std::string name;
  std::optional<JsonNode> params;
};

ControllerChoice readController(const JsonNode& node) {
  node.expectObject({"name", "params"});
  ControllerChoice c;
  const JsonNode name = node.at("name");
  c.name = name.asString();
  if (control::ControllerRegistry::instance().find(c.name) == nullptr) {
    name.fail(fmt::format("the name of a registered controller ({})",
                          fmt::join(control::ControllerRegistry::instance().names(), ", ")));
  }
  c.params = node.find("params");
  return c;
}

Pose2D readPose(const JsonNode& node) {
  if (node.isArray()) {
    const auto v = node.asNumbers(3);
    return {v[0], v[1], wrapToPi(v[2])};
  }
  node.expectObject({"x_m", "y_m", "theta_rad"});
  return {node.number("x_m"), node.number("y_m"), wrapToPi(node.number("theta_rad", 0.0, -1e3, 1e3))};
}

bool isConnected(const std::vector<Vec2>& points, double range_m) {
  if (points.size() < 2) {
    return true;
  }
  std::vector<bool> seen(points.size(), false);
  std::vector<std::size_t> stack{0};
  seen[0] = true;
  std::size_t reached = 1;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    for (std::size_t j = 0; j < points.size(); ++j) {
      if (!seen[j] && distance(points[i], points[j]) <= range_m) {
        seen[j] = true;
        ++reached;
        stack.push_back(j);
      }
    }
  }
  return reached == points.size();
}

}  // namespace

Scenario parseScenario(const std::string& text, const std::string& source, std::optional<std::uint64_t> seed_override) {
  const JsonDocument doc = JsonDocument::parse(text, source);
  const JsonNode root = doc.root();
  root.expectObject({"name", "description", "arena", "duration_s", "dt_s", "control_period_s", "log_period_s", "seed",
                     "collisions", "channel", "noise", "stop_when", "defaults", "robots", "random_start"});
  Scenario s;
  s.source = source;
  s.document = root.raw();
  s.name = root.pathComponent("name", "scenario");
  s.description = root.string("description", "");
  if (auto a = root.find("arena")) {
    s.arena = arenaFromJson(*a);
  }
  s.duration_s = root.number("duration_s", s.duration_s, 1e-3, 86400.0);
  s.dt_s = root.number("dt_s", s.dt_s, 1e-5, 0.1);
  s.control_period_s = root.number("control_period_s", s.control_period_s, s.dt_s, 10.0);
  s.log_period_s = root.number("log_period_s", s.log_period_s, s.dt_s, 60.0);
  s.seed = static_cast<std::uint64_t>(root.integer("seed", 1, 0, INT64_MAX));
  if (seed_override) {
    s.seed = *seed_override;
  }
  s.collisions = root.boolean("collisions", true);
  if (auto c = root.find("channel")) {
    s.channel = sim::channelConfigFromJson(*c);
  }
  if (auto n = root.find("noise")) {
    n->expectObject(
        {"process_position_m_sqrt_s", "process_theta_rad_sqrt_s", "measurement_position_m", "measurement_theta_rad"});
    s.noise.process_position_m_sqrt_s = n->number("process_position_m_sqrt_s", 0.0, 0.0, 1.0);
    s.noise.process_theta_rad_sqrt_s = n->number("process_theta_rad_sqrt_s", 0.0, 0.0, 10.0);
    s.noise.measurement_position_m = n->number("measurement_position_m", 0.0, 0.0, 1.0);
    s.noise.measurement_theta_rad = n->number("measurement_theta_rad", 0.0, 0.0, 10.0);
  }
  if (auto st = root.find("stop_when")) {
    st->expectObject({"spread_below_m"});
    if (st->has("spread_below_m")) {
      s.stop_spread_below_m = st->number("spread_below_m", 0.0, 100.0);
    }
  }

  ModelConfig default_model;
  std::optional<ControllerChoice> default_controller;
  if (auto d = root.find("defaults")) {
    d->expectObject({"model", "controller"});
    if (auto m = d->find("model")) {
      default_model = readModel(*m, default_model);
    }
    if (auto c = d->find("controller")) {
      default_controller = readController(*c);
    }
  }

  struct Pending {
    RobotSpec spec;
    ControllerChoice controller;
    std::string where;
  };
  std::vector<Pending> pending;
  std::set<int> ids;
  if (auto robots = root.find("robots")) {
    for (const auto& r : robots->elements()) {
      r.expectObject({"id", "name", "pose", "model", "controller"});
      Pending p;
      const JsonNode id = r.at("id");
      p.spec.id = RobotId{static_cast<int>(id.asInteger(0, 1000000))};
      if (!ids.insert(p.spec.id.value).second) {
        id.failWith(fmt::format("robot id {} is used twice", p.spec.id.value));
      }
      p.spec.name = r.string("name", fmt::format("epuck-{}", p.spec.id.value));
      p.spec.initial_pose = readPose(r.at("pose"));
      if (!s.arena.inside(p.spec.initial_pose.position())) {
        r.at("pose").failWith("initial pose lies outside the arena");
      }
      p.spec.model = r.has("model") ? readModel(r.at("model"), default_model) : default_model;
      if (r.has("controller")) {
        p.controller = readController(r.at("controller"));
      } else if (default_controller) {
        p.controller = *default_controller;
      } else {
        r.failWith("robot has no controller and there is no defaults/controller");
      }
      p.where = r.pointer();
      pending.push_back(std::move(p));
    }
  }
  if (auto rs = root.find("random_start")) {
    rs->expectObject({"count", "min_separation_m", "margin_m", "first_id", "require_connected"});
    const bool require_connected = rs->boolean("require_connected", false);
    const auto count = rs->integer("count", 8, 1, 1000);
    const double sep = rs->number("min_separation_m", 0.2, 0.0, 10.0);
    const double margin = rs->number("margin_m", 0.15, 0.0, 10.0);
    int next_id = static_cast<int>(rs->integer("first_id", ids.empty() ? 1 : *ids.rbegin() + 1, 0, 1000000));
    if (!default_controller) {
      rs->failWith("random_start needs defaults/controller");
    }
    std::mt19937_64 rng(s.seed ^ 0x5DEECE66DULL);
    std::uniform_real_distribution<double> ux(margin, s.arena.width_m - margin);
    std::uniform_real_distribution<double> uy(margin, s.arena.height_m - margin);
    std::uniform_real_distribution<double> ut(-kPi, kPi);
    std::vector<Vec2> fixed;
    for (const auto& p : pending) {
      fixed.push_back(p.spec.initial_pose.position());
    }
    std::vector<Vec2> placed;
    std::vector<double> headings;
    bool connected = false;
    for (int layout = 0; layout < 1000 && !connected; ++layout) {
      placed = fixed;
      headings.clear();
      for (std::int64_t k = 0; k < count; ++k) {
        Vec2 candidate;
        bool ok = false;
        for (int attempt = 0; attempt < 10000 && !ok; ++attempt) {
          candidate = {ux(rng), uy(rng)};
          ok = s.arena.distanceToObstacles(candidate) > default_model.body_radius_m + 0.01;
          for (const Vec2& q : placed) {
            ok = ok && distance(candidate, q) >= sep;
          }
        }
        if (!ok) {
          rs->failWith(
              fmt::format("cannot place {} robots {} m apart inside the margin; lower count or "
                          "min_separation_m",
                          count, sep));
        }
        placed.push_back(candidate);
        headings.push_back(ut(rng));
      }
      connected = !require_connected || isConnected(placed, s.channel.sensing_range_m);
    }
    if (!connected) {
      rs->failWith(
          fmt::format("no connected layout found for sensing range {} m in 1000 tries; "
                      "raise the range or lower min_separation_m",
                      s.channel.sensing_range_m));
    }
    for (std::size_t k = 0; k < headings.size(); ++k) {
      while (ids.count(next_id) != 0) {
        ++next_id;
      }
      ids.insert(next_id);
      const Vec2 c = placed[fixed.size() + k];
      Pending p;
      p.spec.id = RobotId{next_id};
      p.spec.name = fmt::format("epuck-{}", next_id);
      p.spec.initial_pose = {c.x, c.y, headings[k]};
      p.spec.model = default_model;
      p.controller = *default_controller;
      p.where = rs->pointer();
      pending.push_back(std::move(p));
    }
  }
  if (pending.empty()) {
    root.failWith("the scenario has no robots (give \"robots\" or \"random_start\")");
  }
  const auto& registry = control::ControllerRegistry::instance();
  for (auto& p : pending) {
    p.spec.controller = p.controller.name;
    const auto* info = registry.find(p.controller.name);
    if (p.controller.params) {
      p.spec.params = control::ParamSet::fromJson(info->params, *p.controller.params, info->name);
    } else {
      p.spec.params = control::ParamSet::resolve(info->params, {}, info->name);
    }
    s.robots.push_back(std::move(p.spec));
  }
  std::sort(s.robots.begin(), s.robots.end(), [](const RobotSpec& a, const RobotSpec& b) { return a.id < b.id; });
  return s;
}

Scenario loadScenario(const std::string& path, std::optional<std::uint64_t> seed_override) {
  const JsonDocument doc = JsonDocument::loadFile(path);  // reports unreadable files and syntax errors
  return parseScenario(doc.root().raw().dump(), path, seed_override);
}

}  // namespace morepucks::sim
