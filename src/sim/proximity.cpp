// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/proximity.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "morepucks/model/geometry.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The surfaces near one robot, gathered once for its eight sensors.
struct NearbySurfaces {
  bool walls = false;
  std::vector<const CircleObstacle*> circles;
  std::vector<const Polygon*> polygons;
  std::vector<const ProximityTarget*> discs;
};

NearbySurfaces gather(Vec2 centre, double reach_m, const Arena& arena, const std::vector<ProximityTarget>& others) {
  NearbySurfaces s;
  s.walls = arena.distanceToWalls(centre) < reach_m;
  for (const auto& o : arena.obstacles) {
    if (signedDistance(o, centre) >= reach_m) {
      continue;
    }
    if (const auto* c = std::get_if<CircleObstacle>(&o)) {
      s.circles.push_back(c);
    } else {
      s.polygons.push_back(&std::get<PolygonObstacle>(o).polygon);
    }
  }
  for (const auto& t : others) {
    // (squared, with a margin over rounding: a disc too many costs a little, never a reading)
    const double within = reach_m + t.radius_m + 1e-9;
    if (squaredNorm(t.center_m - centre) < within * within) {
      s.discs.push_back(&t);
    }
  }
  return s;
}

/// Distance along the unit direction d from o (inside the rectangle) to its boundary; 0 outside.
double rayToWalls(Vec2 o, Vec2 d, const Arena& arena) {
  if (!arena.inside(o)) {
    return 0.0;
  }
  double t = kInf;
  if (d.x > 0.0) t = std::min(t, (arena.width_m - o.x) / d.x);
  if (d.x < 0.0) t = std::min(t, -o.x / d.x);
  if (d.y > 0.0) t = std::min(t, (arena.height_m - o.y) / d.y);
  if (d.y < 0.0) t = std::min(t, -o.y / d.y);
  return t;
}

/// Distance along d from o to the circle; 0 when o is inside it; +inf when the ray misses.
double rayToCircle(Vec2 o, Vec2 d, Vec2 centre, double radius_m) {
  const Vec2 m = o - centre;
  const double c = squaredNorm(m) - radius_m * radius_m;
  if (c <= 0.0) {
    return 0.0;
  }
  const double b = dot(m, d);
  const double disc = b * b - c;
  if (b >= 0.0 || disc < 0.0) {
    return kInf;
  }
  return -b - std::sqrt(disc);
}

/// Distance along d from o to the polygon's boundary; 0 when o is inside it; +inf when it misses.
double rayToPolygon(Vec2 o, Vec2 d, const Polygon& polygon) {
  if (contains(polygon, o)) {
    return 0.0;
  }
  double best = kInf;
  const auto& v = polygon.vertices;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Vec2 a = v[i];
    const Vec2 e = v[(i + 1) % v.size()] - a;
    const double denom = cross(d, e);
    if (std::abs(denom) < 1e-15) {
      continue;  // parallel: the neighbouring edges catch a grazing hit
    }
    const Vec2 w = a - o;
    const double t = cross(w, e) / denom;
    const double u = cross(w, d) / denom;
    if (t >= 0.0 && u >= 0.0 && u <= 1.0) {
      best = std::min(best, t);
    }
  }
  return best;
}

double castRay(Vec2 o, Vec2 d, const Arena& arena, const NearbySurfaces& s) {
  double t = s.walls ? rayToWalls(o, d, arena) : kInf;
  for (const auto* c : s.circles) {
    t = std::min(t, rayToCircle(o, d, c->center_m, c->radius_m));
  }
  for (const auto* p : s.polygons) {
    t = std::min(t, rayToPolygon(o, d, *p));
  }
  for (const auto* disc : s.discs) {
    t = std::min(t, rayToCircle(o, d, disc->center_m, disc->radius_m));
  }
  return t;
}

}  // namespace

double ProximityModel::response(double distance_m) const {
  if (!(distance_m < range_m)) {
    return 0.0;
  }
  if (distance_m <= 0.0) {
    return contact_reading;
  }
  const double floor = std::exp(-range_m / decay_length_m);
  return contact_reading * (std::exp(-distance_m / decay_length_m) - floor) / (1.0 - floor);
}

double ProximityModel::sensitivity(double off_axis_rad) const {
  const double a = std::abs(off_axis_rad);
  if (half_aperture_rad <= 0.0) {
    return a == 0.0 ? 1.0 : 0.0;
  }
  if (a > half_aperture_rad) {
    return 0.0;
  }
  const double q = a / half_aperture_rad;
  return 1.0 - 0.5 * q * q;
}

double ProximityModel::rayAngle(int k) const {
  if (rays <= 1) {
    return 0.0;
  }
  return half_aperture_rad * (2.0 * k / (rays - 1) - 1.0);
}

ProximityModel proximityModelFromJson(const JsonNode& c) {
  c.expectObject(
      {"enabled", "contact_reading", "decay_length_m", "range_m", "half_aperture_rad", "rays", "noise_sigma"});
  ProximityModel m;
  m.enabled = c.boolean("enabled", m.enabled);
  m.contact_reading = c.number("contact_reading", m.contact_reading, 1.0, kMaxProximityReading);
  m.decay_length_m = c.number("decay_length_m", m.decay_length_m, 1e-4, 1.0);
  m.range_m = c.number("range_m", m.range_m, 1e-3, 1.0);
  m.half_aperture_rad = c.number("half_aperture_rad", m.half_aperture_rad, 0.0, 1.5);
  m.rays = static_cast<int>(c.integer("rays", m.rays, 1, 31));
  if (m.rays % 2 == 0) {
    c.at("rays").failWith("expected an odd number of rays (one on the axis), got " + std::to_string(m.rays));
  }
  m.noise_sigma = c.number("noise_sigma", m.noise_sigma, 0.0, kMaxProximityReading);
  return m;
}

ProximityReadings emulateProximity(const Pose2D& robot, double body_radius_m, const Arena& arena,
                                   const std::vector<ProximityTarget>& others, const ProximityModel& model) {
  ProximityReadings out{};
  const NearbySurfaces near = gather(robot.position(), model.reach_m(body_radius_m), arena, others);
  if (!near.walls && near.circles.empty() && near.polygons.empty() && near.discs.empty()) {
    return out;
  }
  const int rays = std::max(1, model.rays);
  // A sensor casts only against the robots that could be within its range: a disc whose nearest
  // point lies range_m or more from the sensor gives every ray t >= range_m, a zero response, so
  // leaving it out changes no reading (and a sensor with nothing in range casts no ray at all).
  NearbySurfaces for_sensor = near;
  const bool fixed_surfaces = near.walls || !near.circles.empty() || !near.polygons.empty();
  // The sensors' positions as toWorld(robot, epuckProximitySensorPosition(i, r)) gives them, with
  // the heading's cosine and sine taken once instead of once per sensor (the same numbers).
  static const std::array<Vec2, kEpuckProximitySensors> kUnit = [] {
    std::array<Vec2, kEpuckProximitySensors> u{};
    for (std::size_t i = 0; i < u.size(); ++i) {
      u[i] = {std::cos(kEpuckProximityAxes_rad[i]), std::sin(kEpuckProximityAxes_rad[i])};
    }
    return u;
  }();
  const double c = std::cos(robot.theta_rad);
  const double s = std::sin(robot.theta_rad);
  // The rays' directions in a sensor's frame (its axis along x), turned to the world by the
  // sensor's and the robot's rotations: a rounding's difference from the cosine and sine of the
  // summed angle, for a fortieth of the trigonometry.
  std::array<Vec2, 31> in_cone{};  // (ProximityModel allows at most 31 rays)
  const int cone_rays = std::min<int>(rays, static_cast<int>(in_cone.size()));
  for (int k = 0; k < cone_rays; ++k) {
    in_cone[static_cast<std::size_t>(k)] = headingVector(model.rayAngle(k));
  }
  for (std::size_t i = 0; i < kEpuckProximitySensors; ++i) {
    const Vec2 local{body_radius_m * kUnit[i].x, body_radius_m * kUnit[i].y};
    const Vec2 origin = robot.position() + Vec2{c * local.x - s * local.y, s * local.x + c * local.y};
    for_sensor.discs.clear();
    for (const auto* disc : near.discs) {
      const double within = model.range_m + disc->radius_m + 2e-9;  // (+ rounding's share)
      if (squaredNorm(disc->center_m - origin) < within * within) {
        for_sensor.discs.push_back(disc);
      }
    }
    if (!fixed_surfaces && for_sensor.discs.empty()) {
      continue;  // nothing within the sensor's range: 0
    }
    const Vec2 axis{c * kUnit[i].x - s * kUnit[i].y, s * kUnit[i].x + c * kUnit[i].y};
    double best = 0.0;
    for (int k = 0; k < cone_rays; ++k) {
      const Vec2 u = in_cone[static_cast<std::size_t>(k)];
      const Vec2 direction{axis.x * u.x - axis.y * u.y, axis.y * u.x + axis.x * u.y};
      const double t = castRay(origin, direction, arena, for_sensor);
      best = std::max(best, model.sensitivity(model.rayAngle(k)) * model.response(t));
    }
    out[i] = best;
  }
  return out;
}

std::vector<ProximityReadings> emulateGroupProximity(const std::vector<ProximityBody>& bodies, const Arena& arena,
                                                     const ProximityModel& model) {
  std::vector<ProximityReadings> out;
  out.reserve(bodies.size());
  std::vector<ProximityTarget> others;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    others.clear();
    const double reach = model.reach_m(bodies[i].radius_m);
    for (std::size_t j = 0; j < bodies.size(); ++j) {
      const Vec2 c = bodies[j].pose.position();
      if (j != i && distance(bodies[i].pose.position(), c) - bodies[j].radius_m < reach) {
        others.push_back({c, bodies[j].radius_m});
      }
    }
    out.push_back(emulateProximity(bodies[i].pose, bodies[i].radius_m, arena, others, model));
  }
  return out;
}

void addProximityNoise(ProximityReadings& readings, const ProximityModel& model, std::mt19937_64& rng) {
  if (!(model.noise_sigma > 0.0)) {
    return;
  }
  std::normal_distribution<double> noise(0.0, model.noise_sigma);
  for (auto& r : readings) {
    r = std::clamp(r + noise(rng), 0.0, kMaxProximityReading);
  }
}

std::array<std::int16_t, kEpuckProximitySensors> toFirmwareReadings(const ProximityReadings& readings) {
  std::array<std::int16_t, kEpuckProximitySensors> out{};
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const double r = std::isfinite(readings[i]) ? std::clamp(readings[i], 0.0, kMaxProximityReading) : 0.0;
    out[i] = static_cast<std::int16_t>(std::lround(r));
  }
  return out;
}

}  // namespace morepucks::sim
