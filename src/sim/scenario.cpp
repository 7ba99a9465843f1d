// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/scenario.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include "morepucks/control/controller_block.hpp"
#include "morepucks/control/graph.hpp"
#include "morepucks/control/plugin_loader.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/sim/group_graph.hpp"

namespace morepucks::sim {
namespace {

control::LagrangianParams readLagrangian(const JsonNode& node, control::LagrangianParams p) {
  node.expectObject(
      {"gravity_mass_kg", "nu_dot_rad_s", "nu_ddot_rad_s2", "mu_over_r3_1_s2", "damping_n_s_m", "origin_m"});
  p.gravity_mass_kg = node.number("gravity_mass_kg", p.gravity_mass_kg, 0.0, 1e6);
  p.nu_dot_rad_s = node.number("nu_dot_rad_s", p.nu_dot_rad_s, -100.0, 100.0);
  p.nu_ddot_rad_s2 = node.number("nu_ddot_rad_s2", p.nu_ddot_rad_s2, -100.0, 100.0);
  p.mu_over_r3_1_s2 = node.number("mu_over_r3_1_s2", p.mu_over_r3_1_s2, 0.0, 1e4);
  p.damping_n_s_m = node.number("damping_n_s_m", p.damping_n_s_m, 0.0, 1e6);
  if (auto o = node.find("origin_m")) {
    p.origin_m = o->asVec2();
  }
  return p;
}

ModelConfig readModel(const JsonNode& node, ModelConfig m) {
  node.expectObject({"type", "max_speed_m_s", "max_accel_m_s2", "max_force_n", "mass_kg", "damping_1_s",
                     "velocity_gain_1_s", "lookahead_m", "body_radius_m", "wheel_diameter_m", "axle_m",
                     "max_speed_steps_s", "lagrangian"});
  if (auto t = node.find("type")) {
    const std::string type = t->asChoice({"epuck", "single_integrator", "double_integrator", "lagrangian"});
    m.kind = type == "epuck"               ? ModelKind::epuck
             : type == "single_integrator" ? ModelKind::single_integrator
             : type == "double_integrator" ? ModelKind::double_integrator
                                           : ModelKind::lagrangian;
  }
  m.max_speed_m_s = node.number("max_speed_m_s", m.max_speed_m_s, 1e-4, 10.0);
  m.max_accel_m_s2 = node.number("max_accel_m_s2", m.max_accel_m_s2, 1e-4, 1e6);
  m.max_force_n = node.number("max_force_n", m.max_force_n, 1e-6, 1e6);
  m.mass_kg = node.number("mass_kg", m.mass_kg, 1e-6, 1e6);
  m.damping_1_s = node.number("damping_1_s", m.damping_1_s, 0.0, 1000.0);
  m.velocity_gain_1_s = node.number("velocity_gain_1_s", m.velocity_gain_1_s, 0.0, 1000.0);
  m.lookahead_m = node.number("lookahead_m", m.lookahead_m, 1e-3, 0.5);
  m.body_radius_m = node.number("body_radius_m", m.body_radius_m, 0.0, 1.0);
  m.epuck.wheel_diameter_m = node.number("wheel_diameter_m", m.epuck.wheel_diameter_m, 0.01, 0.2);
  m.epuck.axle_m = node.number("axle_m", m.epuck.axle_m, 0.01, 0.5);
  m.epuck.max_speed_steps_s = node.number("max_speed_steps_s", m.epuck.max_speed_steps_s, 1.0, 1000.0);
  m.epuck.body_radius_m = m.body_radius_m;
  if (auto l = node.find("lagrangian")) {
    if (m.kind != ModelKind::lagrangian) {
      l->failWith("\"lagrangian\" parameters need \"type\": \"lagrangian\"");
    }
    m.lagrangian = readLagrangian(*l, m.lagrangian);
  }
  return m;
}

Pose2D readPose(const JsonNode& node) {
  if (node.isArray()) {
    const auto v = node.asNumbers(3);
    return {v[0], v[1], wrapToPi(v[2])};
  }
  node.expectObject({"x_m", "y_m", "theta_rad"});
  return {node.number("x_m"), node.number("y_m"), wrapToPi(node.number("theta_rad", 0.0, -1e3, 1e3))};
}

void readActiveWindow(const JsonNode& node, RobotSpec& spec) {
  spec.active_from_s = node.number("active_from_s", 0.0, 0.0, 1e7);
  if (auto u = node.find("active_until_s")) {
    spec.active_until_s = u->asNumber(0.0, 1e7);
    if (*spec.active_until_s <= spec.active_from_s) {
      u->failWith(fmt::format("active_until_s ({} s) must be after active_from_s ({} s)", *spec.active_until_s,
                              spec.active_from_s));
    }
  }
}

/// The arena's obstacles for the placement checks: circles bucketed in square cells of a reach
/// given, polygons apart. nearest(p) is the smallest signed distance from p to the polygons and to
/// the circles whose surface lies within the reach (+inf when none), so a test "distance to the
/// obstacles above t" with t below the reach decides as Arena::distanceToObstacles would, at a
/// cost that does not grow with the number of circles.
class ObstacleIndex {
 public:
  ObstacleIndex(const Arena& arena, double reach_m) : reach_m_(reach_m) {
    for (const auto& o : arena.obstacles) {
      add(o);
    }
  }
  void add(const Obstacle& o) {
    if (const auto* c = std::get_if<CircleObstacle>(&o); c != nullptr && reach_m_ > 0.0) {
      max_radius_m_ = std::max(max_radius_m_, c->radius_m);
      circles_[key(cell(c->center_m.x), cell(c->center_m.y))].push_back(*c);
    } else {
      others_.push_back(o);
    }
  }
  double nearest(Vec2 p) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& o : others_) {
      best = std::min(best, signedDistance(o, p));
    }
    // A circle whose surface is within the reach has its centre within reach + its radius: the
    // cells that far around (each cell is the reach wide, so radius / reach more of them).
    const auto span = static_cast<std::int64_t>(std::ceil((reach_m_ + max_radius_m_) / reach_m_));
    const std::int64_t cx = cell(p.x);
    const std::int64_t cy = cell(p.y);
    for (std::int64_t dx = -span; dx <= span && !circles_.empty(); ++dx) {
      for (std::int64_t dy = -span; dy <= span; ++dy) {
        const auto it = circles_.find(key(cx + dx, cy + dy));
        if (it != circles_.end()) {
          for (const CircleObstacle& c : it->second) {
            best = std::min(best, signedDistance(Obstacle{c}, p));
          }
        }
      }
    }
    return best;
  }

 private:
  std::int64_t cell(double v) const { return static_cast<std::int64_t>(std::floor(v / reach_m_)); }
  static std::int64_t key(std::int64_t x, std::int64_t y) { return x * 4000037LL + y; }
  double reach_m_;
  double max_radius_m_ = 0.0;
  std::unordered_map<std::int64_t, std::vector<CircleObstacle>> circles_;
  std::vector<Obstacle> others_;
};

/// Adds {"count", "radius_m": [min, max], "clearance_m", "margin_m"} random circle obstacles to the
/// arena: each clear of the walls by margin_m, of the other obstacles and of the given robot starts
/// by clearance_m (surface to centre). Returns clearance_m, which random starts then keep too.
/// Drawn from their own generator, so adding them does not move the random starts.
double addRandomObstacles(const JsonNode& node, Scenario& s, const std::vector<Vec2>& starts) {
  node.expectObject({"count", "radius_m", "clearance_m", "margin_m"});
  const auto count = node.integer("count", 5, 0, 100000);
  std::vector<double> radius{0.05, 0.1};
  if (auto r = node.find("radius_m")) {
    radius = r->asNumbers(2);
    if (!(radius[0] > 0.0 && radius[0] <= radius[1] && radius[1] < 0.5 * std::min(s.arena.width_m, s.arena.height_m))) {
      r->failWith("expected [min, max] radii with 0 < min <= max, smaller than half the arena");
    }
  }
  const double clearance = node.number("clearance_m", 0.15, 0.0, 10.0);
  const double margin = node.number("margin_m", 0.0, 0.0, 10.0);
  std::mt19937_64 rng(s.seed ^ 0x0B57AC1E5ULL);
  std::uniform_real_distribution<double> ur(radius[0], radius[1]);
  ObstacleIndex index(s.arena, radius[1] + clearance + 1e-9);  // (the largest r + clearance tested)
  for (std::int64_t k = 0; k < count; ++k) {
    bool ok = false;
    for (int attempt = 0; attempt < 10000 && !ok; ++attempt) {
      const double r = ur(rng);
      std::uniform_real_distribution<double> ux(margin + r, s.arena.width_m - margin - r);
      std::uniform_real_distribution<double> uy(margin + r, s.arena.height_m - margin - r);
      const Vec2 c{ux(rng), uy(rng)};
      ok = index.nearest(c) >= r + clearance;
      for (const Vec2& p : starts) {
        ok = ok && distance(c, p) >= r + clearance;
      }
      if (ok) {
        s.arena.obstacles.push_back(CircleObstacle{c, r});
        index.add(s.arena.obstacles.back());
      }
    }
    if (!ok) {
      node.failWith(
          fmt::format("cannot place {} obstacles {} m clear of each other and the starts; lower count, "
                      "radius_m or clearance_m",
                      count, clearance));
    }
  }
  return clearance;
}

/// A robot already placed, for the separation and connectivity checks of later groups.
struct Placed {
  Vec2 position;
  double from_s = 0.0;
  std::optional<double> until_s;
  bool activeAt(double t) const { return from_s <= t && (!until_s || t < *until_s); }
};

/// One group of random_start: how many robots, where, when.
struct StartGroup {
  std::int64_t count = 8;
  double min_separation_m = 0.2;
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;  ///< where the robots may start
  int first_id = 1;
  bool require_connected = false;
  std::optional<double> min_lambda2;  ///< the weighted lambda_2 at the start must exceed it
  const Shape* clear_of = nullptr;    ///< robots start at least clear_of_m from this shape
  double clear_of_m = 0.0;
  RobotSpec window;  ///< active_from_s / active_until_s of every robot of the group
};

StartGroup readStartGroup(const JsonNode& g, const Scenario& s, const std::set<int>& ids) {
  g.expectObject({"count", "min_separation_m", "margin_m", "region_m", "first_id", "require_connected", "min_lambda2",
                  "active_from_s", "active_until_s", "clear_of"});
  StartGroup group;
  group.count = g.integer("count", 8, 1, 100000);
  group.min_separation_m = g.number("min_separation_m", 0.2, 0.0, 10.0);
  const double margin = g.number("margin_m", 0.15, 0.0, 10.0);
  group.x_min = margin;
  group.y_min = margin;
  group.x_max = s.arena.width_m - margin;
  group.y_max = s.arena.height_m - margin;
  if (auto r = g.find("region_m")) {
    if (g.has("margin_m")) {
      r->failWith("give region_m or margin_m, not both");
    }
    const auto v = r->asNumbers(4);
    if (!(v[0] < v[2] && v[1] < v[3])) {
      r->failWith("expected [x_min, y_min, x_max, y_max] with x_min < x_max and y_min < y_max");
    }
    if (!s.arena.inside({v[0], v[1]}) || !s.arena.inside({v[2], v[3]})) {
      r->failWith("the region must lie inside the arena");
    }
    group.x_min = v[0];
    group.y_min = v[1];
    group.x_max = v[2];
    group.y_max = v[3];
  }
  if (!(group.x_min < group.x_max && group.y_min < group.y_max)) {
    g.failWith("margin_m leaves no room in the arena");
  }
  group.first_id = static_cast<int>(g.integer("first_id", ids.empty() ? 1 : *ids.rbegin() + 1, 0, 1000000));
  group.require_connected = g.boolean("require_connected", false);
  if (auto l = g.find("min_lambda2")) {
    if (!std::isfinite(s.channel.sensing_range_m)) {
      l->failWith("min_lambda2 needs a finite channel.sensing_range_m (the weighted graph is defined within it)");
    }
    group.min_lambda2 = l->asNumber(0.0, 1e6);
  }
  if (auto c = g.find("clear_of")) {
    c->expectObject({"geometry", "distance_m"});
    const JsonNode name = c->at("geometry");
    group.clear_of = s.geometry.find(name.asString());
    if (group.clear_of == nullptr) {
      name.failWith(fmt::format(
          "no geometry named \"{}\" in the scenario's \"geometry\" ({})", name.asString(),
          s.geometry.empty() ? std::string("none declared") : fmt::format("{}", fmt::join(s.geometry.names(), ", "))));
    }
    group.clear_of_m = c->number("distance_m", 0.0, 10.0);
  }
  readActiveWindow(g, group.window);
  return group;
}

/// Whether the robots active when the group joins (the earlier ones and the new layout) meet the
/// group's connectivity requirements.
bool layoutAccepted(const StartGroup& group, const std::vector<Placed>& placed, const Scenario& s) {
  if (!group.require_connected && !group.min_lambda2) {
    return true;
  }
  std::vector<Vec2> active;
  for (const Placed& p : placed) {
    if (p.activeAt(group.window.active_from_s)) {
      active.push_back(p.position);
    }
  }
  const GroupGraph graph = groupGraph(active, s.channel);  // (sparse: near-linear in the robots)
  if (group.require_connected && graph.components > 1) {
    return false;
  }
  if (group.min_lambda2 && active.size() >= 2) {
    return graph.lambda2_true && *graph.lambda2_true > *group.min_lambda2;
  }
  return true;
}

/// The robots placed so far, bucketed in square cells of the separation asked, so that a candidate
/// is checked against the few nearby: the answer of checking every one, in O(1) at a given density.
class SeparationGrid {
 public:
  SeparationGrid(double separation_m, const std::vector<Placed>& placed) : separation_m_(separation_m) {
    for (const Placed& p : placed) {
      add(p.position);
    }
  }
  void add(Vec2 p) {
    if (separation_m_ > 0.0) {
      cells_[key(cell(p.x), cell(p.y))].push_back(p);
    }
  }
  bool clear(Vec2 c) const {
    if (!(separation_m_ > 0.0)) {
      return true;
    }
    const std::int64_t cx = cell(c.x);
    const std::int64_t cy = cell(c.y);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = cells_.find(key(cx + dx, cy + dy));
        if (it == cells_.end()) {
          continue;
        }
        for (const Vec2& q : it->second) {
          if (distance(c, q) < separation_m_) {
            return false;
          }
        }
      }
    }
    return true;
  }

 private:
  std::int64_t cell(double v) const { return static_cast<std::int64_t>(std::floor(v / separation_m_)); }
  static std::int64_t key(std::int64_t x, std::int64_t y) { return x * 4000037LL + y; }
  double separation_m_;
  std::unordered_map<std::int64_t, std::vector<Vec2>> cells_;
};

std::vector<RobotSpec> placeGroup(const StartGroup& group, const JsonNode& where, const Scenario& s,
                                  const ModelConfig& model, double obstacle_clearance_m, std::vector<Placed>& placed,
                                  std::mt19937_64& rng, std::set<int>& ids) {
  std::uniform_real_distribution<double> ux(group.x_min, group.x_max);
  std::uniform_real_distribution<double> uy(group.y_min, group.y_max);
  std::uniform_real_distribution<double> ut(-kPi, kPi);
  const std::size_t before = placed.size();
  std::vector<double> headings;
  bool accepted = false;
  for (int layout = 0; layout < 1000 && !accepted; ++layout) {
    placed.resize(before);
    headings.clear();
    SeparationGrid near(group.min_separation_m, placed);
    const double obstacle_gap = std::max(model.body_radius_m + 0.01, obstacle_clearance_m);
    const ObstacleIndex obstacles(s.arena, obstacle_gap + 1e-9);
    for (std::int64_t k = 0; k < group.count; ++k) {
      Vec2 candidate;
      bool ok = false;
      for (int attempt = 0; attempt < 10000 && !ok; ++attempt) {
        candidate = {ux(rng), uy(rng)};
        ok = obstacles.nearest(candidate) > obstacle_gap &&
             (group.clear_of == nullptr || distanceToShape(*group.clear_of, candidate) >= group.clear_of_m) &&
             near.clear(candidate);
      }
      if (!ok) {
        where.failWith(fmt::format("cannot place {} robots {} m apart in the region; lower count or min_separation_m",
                                   group.count, group.min_separation_m));
      }
      placed.push_back({candidate, group.window.active_from_s, group.window.active_until_s});
      near.add(candidate);
      headings.push_back(ut(rng));
    }
    accepted = layoutAccepted(group, placed, s);
  }
  if (!accepted) {
    where.failWith(fmt::format(
        "no {} layout found in 1000 tries for sensing range {} m; raise the range or lower "
        "min_separation_m",
        group.min_lambda2 ? fmt::format("weighted lambda2 > {}", *group.min_lambda2) : std::string("connected"),
        s.channel.sensing_range_m));
  }
  std::vector<RobotSpec> out;
  int next_id = group.first_id;
  for (std::size_t k = 0; k < headings.size(); ++k) {
    while (ids.count(next_id) != 0) {
      ++next_id;
    }
    ids.insert(next_id);
    const Vec2 c = placed[before + k].position;
    RobotSpec spec = group.window;
    spec.id = RobotId{next_id};
    spec.name = fmt::format("epuck-{}", next_id);
    spec.initial_pose = {c.x, c.y, headings[k]};
    spec.model = model;
    out.push_back(std::move(spec));
  }
  return out;
}

/// The scenario-wide settings: name, arena, geometry, times, seed, channel, noise, success, proximity, stop.
void readSettings(const JsonNode& root, Scenario& s, std::optional<std::uint64_t> seed_override) {
  s.name = root.pathComponent("name", "scenario");
  s.description = root.string("description", "");
  if (auto a = root.find("arena")) {
    s.arena = arenaFromJson(*a);
  }
  if (auto g = root.find("geometry")) {
    s.geometry = geometrySetFromJson(*g);
  }
  s.duration_s = root.number("duration_s", s.duration_s, 1e-3, 86400.0);
  s.dt_s = root.number("dt_s", s.dt_s, 1e-5, 0.1);
  s.control_period_s = root.number("control_period_s", s.control_period_s, s.dt_s, 10.0);
  s.log_period_s = root.number("log_period_s", s.log_period_s, s.dt_s, 60.0);
  if (auto l = root.find("logging")) {
    l->expectObject({"format"});
    if (auto f = l->find("format")) {
      s.log_format = log::logFormatFromString(f->asChoice({"csv", "csv.gz"}));
    }
  }
  s.seed = static_cast<std::uint64_t>(root.integer("seed", 1, 0, INT64_MAX));
  if (seed_override) {
    s.seed = *seed_override;
    s.document["seed"] = s.seed;  // the recorded scenario.json reproduces this run, not the file's seed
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
  if (auto su = root.find("success")) {
    s.success = successCriterionFromJson(*su);
  }
  if (auto px = root.find("proximity")) {
    s.proximity = proximityModelFromJson(*px);
  }
  if (auto st = root.find("stop_when")) {
    st->expectObject({"spread_below_m"});
    if (st->has("spread_below_m")) {
      s.stop_spread_below_m = st->number("spread_below_m", 0.0, 100.0);
    }
  }
}

/// A robot before its controller is resolved: its spec, its controller choice and where it was given.
struct PendingRobot {
  RobotSpec spec;
  control::ControllerBlock controller;
  std::string where;
};

/// The "defaults" block: the model and controller of robots that give none.
struct RobotDefaults {
  ModelConfig model;
  std::optional<control::ControllerBlock> controller;
};

RobotDefaults readDefaults(const JsonNode& root) {
  RobotDefaults out;
  if (auto d = root.find("defaults")) {
    d->expectObject({"model", "controller"});
    if (auto m = d->find("model")) {
      out.model = readModel(*m, out.model);
    }
    if (auto c = d->find("controller")) {
      out.controller = control::readControllerBlock(*c);
    }
  }
  return out;
}

/// The robots listed one by one ("robots").
void readRobots(const JsonNode& root, const Scenario& s, const RobotDefaults& defaults,
                std::vector<PendingRobot>& pending, std::set<int>& ids) {
  auto robots = root.find("robots");
  if (!robots) {
    return;
  }
  for (const auto& r : robots->elements()) {
    r.expectObject({"id", "name", "pose", "model", "controller", "active_from_s", "active_until_s"});
    RobotSpec spec;
    const JsonNode id = r.at("id");
    spec.id = RobotId{static_cast<int>(id.asInteger(0, 1000000))};
    if (!ids.insert(spec.id.value).second) {
      id.failWith(fmt::format("robot id {} is used twice", spec.id.value));
    }
    spec.name = r.string("name", fmt::format("epuck-{}", spec.id.value));
    spec.initial_pose = readPose(r.at("pose"));
    if (!s.arena.inside(spec.initial_pose.position())) {
      r.at("pose").failWith("initial pose lies outside the arena");
    }
    spec.model = r.has("model") ? readModel(r.at("model"), defaults.model) : defaults.model;
    if (!r.has("controller") && !defaults.controller) {
      r.failWith("robot has no controller and there is no defaults/controller");
    }
    control::ControllerBlock controller =
        r.has("controller") ? control::readControllerBlock(r.at("controller")) : *defaults.controller;
    readActiveWindow(r, spec);
    pending.push_back({std::move(spec), std::move(controller), r.pointer()});
  }
}

/// The robots placed at random ("random_start", one group or a list), clear of `start_clearance_m`.
void addRandomStarts(const JsonNode& rs, const Scenario& s, const RobotDefaults& defaults, double start_clearance_m,
                     std::vector<PendingRobot>& pending, std::set<int>& ids) {
  if (!defaults.controller) {
    rs.failWith("random_start needs defaults/controller");
  }
  std::vector<JsonNode> groups = rs.isArray() ? rs.elements(1) : std::vector<JsonNode>{rs};
  std::mt19937_64 rng(s.seed ^ 0x5DEECE66DULL);
  std::vector<Placed> placed;
  placed.reserve(pending.size());
  for (const auto& p : pending) {
    placed.push_back({p.spec.initial_pose.position(), p.spec.active_from_s, p.spec.active_until_s});
  }
  for (const JsonNode& g : groups) {
    const StartGroup group = readStartGroup(g, s, ids);
    for (const RobotSpec& spec : placeGroup(group, g, s, defaults.model, start_clearance_m, placed, rng, ids)) {
      pending.push_back({spec, *defaults.controller, g.pointer()});
    }
  }
}

/// Checks every robot's controller in the whole group and adds the robots to the scenario in id order.
void resolveControllers(std::vector<PendingRobot>& pending, Scenario& s) {
  std::vector<RobotId> group;
  group.reserve(pending.size());
  for (const auto& p : pending) {
    group.push_back(p.spec.id);
  }
  std::sort(group.begin(), group.end());
  for (auto& p : pending) {
    p.spec.controller = p.controller.name;
    p.spec.params = p.controller.params;
    control::ResetContext ctx{p.spec.id, group, p.spec.initial_pose, &s.arena, 0};
    ctx.geometry = &s.geometry;
    control::checkControllerBlock(p.controller, ctx);
    s.robots.push_back(std::move(p.spec));
  }
  std::sort(s.robots.begin(), s.robots.end(), [](const RobotSpec& a, const RobotSpec& b) { return a.id < b.id; });
}

/// {"region_m": [x_min, y_min, x_max, y_max], "min_separation_m"}: every go_to_goal robot, in id
/// order, gets a goal drawn from the seed (their own generator: the starts do not move), at least
/// min_separation_m (and the safety distance) from the goals drawn before.
void drawRandomGoals(const JsonNode& node, Scenario& s) {
  node.expectObject({"region_m", "min_separation_m"});
  std::vector<double> region{0.15, 0.15, s.arena.width_m - 0.15, s.arena.height_m - 0.15};
  const JsonNode where = node.find("region_m").value_or(node);
  if (auto r = node.find("region_m")) {
    region = r->asNumbers(4);
  }
  if (!(region[0] < region[2] && region[1] < region[3]) || !s.arena.inside({region[0], region[1]}) ||
      !s.arena.inside({region[2], region[3]})) {
    where.failWith(
        "expected a region_m [x_min, y_min, x_max, y_max] inside the arena with x_min < x_max and y_min < y_max");
  }
  // Goals are for the controlled points, which the filter keeps D_s + 2 l apart.
  double lookahead_m = 0.0;
  for (const RobotSpec& r : s.robots) {
    lookahead_m = std::max(lookahead_m, r.model.controlledPointOffset_m());
  }
  const double separation =
      std::max(node.number("min_separation_m", 0.2, 0.0, 10.0),
               s.safety_filter.enabled ? s.safety_filter.safety_distance_m + 2.0 * lookahead_m : 0.0);
  std::mt19937_64 rng(s.seed ^ 0x6071C0A1ULL);
  std::uniform_real_distribution<double> ux(region[0], region[2]);
  std::uniform_real_distribution<double> uy(region[1], region[3]);
  const auto* info = control::ControllerRegistry::instance().find("go_to_goal");
  std::vector<Vec2> goals;
  for (RobotSpec& r : s.robots) {
    if (r.controller != "go_to_goal" || info == nullptr) {
      continue;
    }
    // a goal the filter lets the controlled point reach: clear of walls and obstacles by its clearance
    const double clearance =
        s.safety_filter.enabled ? 0.5 * s.safety_filter.safety_distance_m + r.model.controlledPointOffset_m() : 0.0;
    bool ok = false;
    Vec2 g;
    for (int attempt = 0; attempt < 10000 && !ok; ++attempt) {
      g = {ux(rng), uy(rng)};
      ok = s.arena.distanceToObstacles(g) > std::max(0.5 * separation, clearance) &&
           (!s.safety_filter.walls || s.arena.inside(g, clearance)) &&
           std::all_of(goals.begin(), goals.end(), [&](Vec2 q) { return distance(g, q) >= separation; });
    }
    if (!ok) {
      node.failWith(
          fmt::format("cannot draw {} goals {} m apart (and {} m clear of walls and obstacles) in the "
                      "region; lower min_separation_m or safety_filter.safety_distance_m, or widen region_m",
                      goals.size() + 1, separation, clearance));
    }
    goals.push_back(g);
    std::map<std::string, control::ParamValue> given = r.params.values();
    given["goal_x_m"] = g.x;
    given["goal_y_m"] = g.y;
    r.params = control::ParamSet::resolve(info->params, given, info->name);
  }
}

}  // namespace

void checkOneOffset(const JsonNode& node, const RobotSpec& first, const RobotSpec& r) {
  const double a = first.model.controlledPointOffset_m();
  const double b = r.model.controlledPointOffset_m();
  if (a != b) {
    node.failWith(
        fmt::format("the safety filter needs one controlled-point offset for every robot (each places its "
                    "neighbours' points with its own): robot {} has {} m, robot {} has {} m",
                    first.id.value, a, r.id.value, b));
  }
}

control::SafetyFilterConfig readSafetyFilter(const JsonNode& node, const std::vector<RobotSpec>& robots,
                                             control::SafetyFilterConfig defaults) {
  const control::SafetyFilterConfig c = control::safetyFilterConfigFromJson(node, defaults);
  if (c.enabled) {
    for (const RobotSpec& r : robots) {
      if (!control::filterSupports(r.model.kind)) {
        node.failWith(
            fmt::format("the safety filter keeps single integrators and e-pucks safe; robot {} is a {} "
                        "(a velocity barrier does not bound a body that carries momentum)",
                        r.id.value, toString(r.model.kind)));
      }
      checkOneOffset(node, robots.front(), r);
    }
  }
  return c;
}

Scenario parseScenario(const std::string& text, const std::string& source, std::optional<std::uint64_t> seed_override) {
  const JsonDocument doc = JsonDocument::parse(text, source);
  const JsonNode root = doc.root();
  root.expectObject({"name",         "description", "arena",   "duration_s",    "dt_s",        "control_period_s",
                     "log_period_s", "logging",     "seed",    "collisions",    "channel",     "noise",
                     "stop_when",    "defaults",    "robots",  "random_start",  "geometry",    "random_obstacles",
                     "proximity",    "success",     "plugins", "safety_filter", "random_goals"});
  Scenario s;
  s.source = source;
  s.document = root.raw();
  // Before any controller name is looked up; recorded absolute so scenario.json reads back anywhere.
  if (const auto plugins = control::loadPluginsField(root, std::filesystem::path(source).parent_path().string());
      !plugins.empty()) {
    s.document["plugins"] = plugins;
  }
  readSettings(root, s, seed_override);
  const RobotDefaults defaults = readDefaults(root);
  std::vector<PendingRobot> pending;
  std::set<int> ids;
  readRobots(root, s, defaults, pending, ids);
  double start_clearance_m = 0.0;  // random starts keep at least this from obstacle surfaces
  if (auto ro = root.find("random_obstacles")) {
    std::vector<Vec2> starts;
    starts.reserve(pending.size());
    for (const auto& p : pending) {
      starts.push_back(p.spec.initial_pose.position());
    }
    start_clearance_m = addRandomObstacles(*ro, s, starts);
  }
  if (auto rs = root.find("random_start")) {
    addRandomStarts(*rs, s, defaults, start_clearance_m, pending, ids);
  }
  if (pending.empty()) {
    root.failWith("the scenario has no robots (give \"robots\" or \"random_start\")");
  }
  resolveControllers(pending, s);
  if (auto f = root.find("safety_filter")) {
    s.safety_filter = readSafetyFilter(*f, s.robots, {});
  }
  if (auto g = root.find("random_goals")) {
    drawRandomGoals(*g, s);
  }
  return s;
}

SuccessCriterion successCriterionFromJson(const JsonNode& node) {
  node.expectObject({"metric", "op", "value"});
  return {node.string("metric"), node.at("op").asChoice({"<", "<=", ">", ">="}), node.number("value")};
}

nlohmann::json toJson(const SuccessCriterion& c) {
  return {{"metric", c.metric}, {"op", c.op}, {"value", c.value}};
}

bool SuccessCriterion::met(const nlohmann::json& metrics) const {
  const nlohmann::json* v = &metrics;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = metric.find('.', start);
    const std::string key = metric.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!v->is_object() || !v->contains(key)) {
      return false;
    }
    v = &v->at(key);
    if (dot == std::string::npos) {
      break;
    }
    start = dot + 1;
  }
  if (!v->is_number() && !v->is_boolean()) {
    return false;  // null: never happened
  }
  const double x = v->is_boolean() ? (v->get<bool>() ? 1.0 : 0.0) : v->get<double>();
  return op == "<" ? x < value : op == "<=" ? x <= value : op == ">" ? x > value : x >= value;
}

Scenario loadScenario(const std::string& path, std::optional<std::uint64_t> seed_override) {
  const JsonDocument doc = JsonDocument::loadFile(path);  // reports unreadable files and syntax errors
  return parseScenario(doc.root().raw().dump(), path, seed_override);
}

}  // namespace morepucks::sim
