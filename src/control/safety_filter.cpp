// SPDX-License-Identifier: GPL-3.0-or-later
// The decentralised safety barrier certificate filter (see safety_filter.hpp).
#include "morepucks/control/safety_filter.hpp"

#include <cmath>
#include <optional>
#include <vector>

#include <fmt/format.h>

#include "morepucks/control/half_plane_qp.hpp"
#include "morepucks/model/arena.hpp"

namespace morepucks::control {

namespace {

/// The velocity of the controlled point that `c` asks for, or nullopt for a kind the filter passes.
std::optional<Vec2> pointVelocity(const Command& c, const ModelConfig& m, const Pose2D& pose) {
  const double l = m.controlledPointOffset_m();
  double v = 0.0;
  double w = 0.0;
  switch (c.kind) {
    case CommandKind::velocity: return c.planar;
    case CommandKind::unicycle:
      v = c.v_m_s;
      w = c.omega_rad_s;
      break;
    case CommandKind::wheel_speeds: {
      const double mps = m.epuck.metresPerStep();
      v = 0.5 * (c.left_steps_s + c.right_steps_s) * mps;
      w = (c.right_steps_s - c.left_steps_s) * mps / m.epuck.axle_m;
      break;
    }
    default: return std::nullopt;
  }
  if (m.kind != ModelKind::epuck) {
    return std::nullopt;
  }
  const double ct = std::cos(pose.theta_rad);
  const double st = std::sin(pose.theta_rad);
  return Vec2{v * ct - l * w * st, v * st + l * w * ct};
}

/// The robot's share of every perceived pair: 2 d'u >= -(gain / 2) h^3, h = |d|^2 - D^2.
void addNeighbours(const ControlInput& in, Vec2 p, double d_m, double gain, std::vector<HalfPlane>& out) {
  for (const Neighbour& n : in.neighbours) {
    if (n.id == in.self || n.distance_m > in.sensing_range_m) {
      continue;  // only what the robot perceives
    }
    Vec2 delta = p - in.controlledPoint(n.pose);
    const double h = dot(delta, delta) - d_m * d_m;
    if (dot(delta, delta) < 1e-18) {
      // Coincident points: the barrier's gradient vanishes where it is most violated. Part along x,
      // the lower id to -x, so that the two robots choose opposite sides.
      delta = {in.self < n.id ? -1e-9 : 1e-9, 0.0};
    }
    out.push_back({delta * 2.0, -0.5 * gain * h * h * h});
  }
}

/// A surface at signed distance d (outward normal n) kept r away, wholly this robot's:
/// h = d|d| - r^2, dh/dt = 2|d| n'u >= -gain h^3.
void addSurface(double d, Vec2 n, double r, double gain, std::vector<HalfPlane>& out) {
  const double h = d * std::abs(d) - r * r;
  // On the surface itself the gradient 2|d| vanishes where h is worst: keep a floor so the barrier
  // still pushes out.
  out.push_back({n * std::max(2.0 * std::abs(d), 1e-9), -gain * h * h * h});
}

void addWalls(const Arena& arena, Vec2 p, double r, double gain, std::vector<HalfPlane>& out) {
  addSurface(p.x, {1.0, 0.0}, r, gain, out);
  addSurface(arena.width_m - p.x, {-1.0, 0.0}, r, gain, out);
  addSurface(p.y, {0.0, 1.0}, r, gain, out);
  addSurface(arena.height_m - p.y, {0.0, -1.0}, r, gain, out);
}

void addObstacles(const Arena& arena, Vec2 p, double r, double gain, std::vector<HalfPlane>& out) {
  constexpr double kStep = 1e-6;  // the signed distance's gradient, by central differences
  for (const Obstacle& o : arena.obstacles) {
    const double d = signedDistance(o, p);
    Vec2 n{signedDistance(o, p + Vec2{kStep, 0.0}) - signedDistance(o, p - Vec2{kStep, 0.0}),
           signedDistance(o, p + Vec2{0.0, kStep}) - signedDistance(o, p - Vec2{0.0, kStep})};
    const double len = std::sqrt(dot(n, n));
    addSurface(d, len > 0.0 ? n / len : Vec2{1.0, 0.0}, r, gain, out);  // the centre of a circle: leave along +x
  }
}

/// The direction to the right of the barrier that binds the nominal command most (the robot faces
/// the neighbour, wall or obstacle of that barrier and steps to its right, along the barrier).
std::optional<Vec2> rightOfTheBinding(const std::vector<HalfPlane>& constraints, Vec2 nominal) {
  double worst = 0.0;
  std::optional<Vec2> right;
  for (const HalfPlane& h : constraints) {
    const double len = std::sqrt(dot(h.a, h.a));
    if (len > 0.0 && (h.b - dot(h.a, nominal)) / len > worst) {
      worst = (h.b - dot(h.a, nominal)) / len;
      right = Vec2{-h.a.y / len, h.a.x / len};  // a points away from the barrier: its right, facing it
    }
  }
  return right;
}

double speedLimit(const ModelConfig& m) {
  return m.kind == ModelKind::epuck ? m.epuck.maxWheelSpeed_m_s() : m.max_speed_m_s;
}

}  // namespace

SafetyFilterConfig safetyFilterConfigFromJson(const JsonNode& node, SafetyFilterConfig c) {
  node.expectObject({"enabled", "safety_distance_m", "gain", "walls", "obstacles", "deadlock_resolution"});
  c.enabled = node.boolean("enabled", c.enabled);
  c.safety_distance_m = node.number("safety_distance_m", c.safety_distance_m, 0.0, 2.0);
  c.gain = node.number("gain", c.gain, 0.0, 1e12);
  c.walls = node.boolean("walls", c.walls);
  c.obstacles = node.boolean("obstacles", c.obstacles);
  c.deadlock_resolution = node.boolean("deadlock_resolution", c.deadlock_resolution);
  return c;
}

nlohmann::json toJson(const SafetyFilterConfig& c) {
  return {{"enabled", c.enabled},     {"safety_distance_m", c.safety_distance_m},
          {"gain", c.gain},           {"walls", c.walls},
          {"obstacles", c.obstacles}, {"deadlock_resolution", c.deadlock_resolution}};
}

bool filterSupports(ModelKind kind) {
  return kind == ModelKind::epuck || kind == ModelKind::single_integrator;
}

SafetyFilter::SafetyFilter(const SafetyFilterConfig& config, const ModelConfig& model)
    : config_(config), model_(model) {}

FilterOutcome SafetyFilter::apply(const Command& nominal, const ControlInput& in) const {
  FilterOutcome out{nominal, false, 0.0, false, false};
  const std::optional<Vec2> u_nom = config_.enabled ? pointVelocity(nominal, model_, in.pose) : std::nullopt;
  if (!u_nom) {
    return out;
  }
  const double l = model_.controlledPointOffset_m();
  const Vec2 p = in.controlledPoint();
  std::vector<HalfPlane> constraints;
  addNeighbours(in, p, config_.safety_distance_m + 2.0 * l, config_.gain, constraints);
  const double clearance_m = 0.5 * config_.safety_distance_m + l;
  if (config_.walls && in.arena != nullptr) {
    addWalls(*in.arena, p, clearance_m, config_.gain, constraints);
  }
  if (config_.obstacles && in.arena != nullptr) {
    addObstacles(*in.arena, p, clearance_m, config_.gain, constraints);
  }
  // The speed disc never shrinks the nominal (a safe command passes untouched); the model's adapter
  // saturates what leaves the filter, in the same direction.
  const double radius = std::max(speedLimit(model_), std::sqrt(dot(*u_nom, *u_nom)));
  HalfPlaneQpResult r = closestFeasible(*u_nom, constraints, radius);
  const double nominal_speed = std::sqrt(dot(*u_nom, *u_nom));
  const bool held = nominal_speed > 0.01 && dot(r.u, *u_nom) < 0.25 * nominal_speed * nominal_speed;
  if (config_.deadlock_resolution && held) {
    // Held back to less than a quarter of a command that is not small: step to the right along the
    // barrier that binds most, at the nominal speed (all robots turning the same way circulate).
    if (const std::optional<Vec2> right = rightOfTheBinding(constraints, *u_nom)) {
      const HalfPlaneQpResult turned = closestFeasible(*right * nominal_speed, constraints, radius);
      if (dot(turned.u, turned.u) > dot(r.u, r.u)) {
        r = turned;
        out.deadlock = true;
      }
    }
  }
  if (r.feasible && !out.deadlock && r.u.x == u_nom->x && r.u.y == u_nom->y) {
    return out;  // already safe: the command is untouched
  }
  out.command = Command::velocity(r.u);
  out.active = true;
  out.infeasible = !r.feasible;
  const Vec2 e = r.u - *u_nom;
  out.deviation_m_s = std::sqrt(dot(e, e));
  return out;
}

}  // namespace morepucks::control
