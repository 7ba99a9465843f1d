// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/sim/proximity.hpp"

#include "support/test_support.hpp"

namespace morepucks::sim {
namespace {

constexpr double kBody = 0.035;

/// The documented curve, written out again: A (e^{-d/l} - e^{-R/l}) / (1 - e^{-R/l}) on [0, R).
double curve(double d, double a = 3500, double l = 0.01, double r = 0.06) {
  if (d >= r) return 0.0;
  const double f = std::exp(-r / l);
  return a * (std::exp(-d / l) - f) / (1.0 - f);
}

Arena emptyArena() {
  return Arena{2.0, 1.5, {}};
}

/// Heading that points IR i's axis along world angle `dir_rad`.
double headingFacing(std::size_t i, double dir_rad) {
  return dir_rad - kEpuckProximityAxes_rad[i];
}

TEST(EpuckProximityLayout, MatchesTheDocumentedAngles) {
  // The Webots model's axes (E-puck.proto, ps0..ps7), which the layout rounds to symmetric values.
  const double expected_deg[] = {-17.23, -45.88, -90.0, -151.49, 151.22, 90.0, 45.79, 17.14};
  for (std::size_t i = 0; i < kEpuckProximitySensors; ++i) {
    EXPECT_NEAR(radToDeg(kEpuckProximityAxes_rad[i]), expected_deg[i], 0.3) << "IR" << i;
    EXPECT_DOUBLE_EQ(kEpuckProximityAxes_rad[i], -kEpuckProximityAxes_rad[7 - i]) << "mirror pair " << i;
    const Vec2 p = epuckProximitySensorPosition(i, kBody);
    EXPECT_NEAR(norm(p), kBody, 1e-15);
  }
  // Clockwise seen from above from the front right: the angles decrease from IR0 to IR3.
  EXPECT_GT(epuckProximitySensorPosition(0, kBody).x, 0.0);
  EXPECT_LT(epuckProximitySensorPosition(0, kBody).y, 0.0);  // IR0 is on the right
  EXPECT_GT(epuckProximitySensorPosition(7, kBody).y, 0.0);  // IR7 on the left
  EXPECT_LT(epuckProximitySensorPosition(3, kBody).x, 0.0);  // IR3 behind
}

TEST(ProximityModel, ResponseCurveTable) {
  const ProximityModel m;
  // Values computed by hand from the formula (docs/configuration.md's table).
  EXPECT_NEAR(m.response(0.0), 3500.0, 1e-9);
  EXPECT_NEAR(m.response(-0.01), 3500.0, 1e-9);
  EXPECT_NEAR(m.response(0.005), 2119.435, 1e-3);
  EXPECT_NEAR(m.response(0.01), 1282.080, 1e-3);
  EXPECT_NEAR(m.response(0.02), 466.153, 1e-3);
  EXPECT_NEAR(m.response(0.03), 165.991, 1e-3);
  EXPECT_NEAR(m.response(0.05), 14.944, 1e-3);
  EXPECT_EQ(m.response(0.06), 0.0);
  EXPECT_EQ(m.response(1.0), 0.0);
  EXPECT_EQ(m.response(std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_GT(m.response(0.0599), 0.0);
}

TEST(ProximityModel, SensitivityIsHalfAtTheConeEdge) {
  ProximityModel m;
  m.half_aperture_rad = 0.4;
  EXPECT_DOUBLE_EQ(m.sensitivity(0.0), 1.0);
  EXPECT_DOUBLE_EQ(m.sensitivity(0.4), 0.5);
  EXPECT_DOUBLE_EQ(m.sensitivity(-0.2), 0.875);
  EXPECT_EQ(m.sensitivity(0.41), 0.0);
  m.rays = 5;
  EXPECT_DOUBLE_EQ(m.rayAngle(0), -0.4);
  EXPECT_DOUBLE_EQ(m.rayAngle(2), 0.0);
  EXPECT_DOUBLE_EQ(m.rayAngle(4), 0.4);
  m.rays = 1;
  EXPECT_DOUBLE_EQ(m.rayAngle(0), 0.0);
}

TEST(Proximity, FacingAWallReadsTheCurveOnTheFacingSensorAndZeroBehind) {
  const ProximityModel m;
  const Arena arena = emptyArena();
  for (double gap : {0.0, 0.003, 0.01, 0.02, 0.035, 0.05, 0.059, 0.07}) {
    // IR0 points straight at the right wall (x = 2); the robot's body is `gap` away from it.
    const Pose2D pose{2.0 - kBody - gap, 0.75, headingFacing(0, 0.0)};
    const auto r = emulateProximity(pose, kBody, arena, {}, m);
    EXPECT_NEAR(r[0], curve(gap), 1e-9) << "gap " << gap;
    EXPECT_EQ(r[3], 0.0);
    EXPECT_EQ(r[4], 0.0);
    EXPECT_EQ(r[5], 0.0);
  }
  // Head on (heading 0): IR0 and IR7 see the wall at the same slant, less than a square sensor would.
  const Pose2D head_on{2.0 - kBody - 0.01, 0.75, 0.0};
  const auto r = emulateProximity(head_on, kBody, arena, {}, m);
  EXPECT_NEAR(r[0], r[7], 1e-9);
  EXPECT_GT(r[0], 0.0);
  EXPECT_LT(r[0], curve(0.01) + 1e-9);
  EXPECT_GT(r[0], r[1]);
  EXPECT_EQ(r[3], 0.0);
  EXPECT_EQ(r[4], 0.0);
}

TEST(Proximity, AWallOnTheRightLightsIr2AndOnTheLeftIr5) {
  const ProximityModel m;
  const Arena arena = emptyArena();
  const double gap = 0.012;
  // The bottom wall (y = 0) is on the right of a robot heading +x, on the left of one heading -x.
  const auto right = emulateProximity({1.0, kBody + gap, 0.0}, kBody, arena, {}, m);
  EXPECT_NEAR(right[2], curve(gap), 1e-9);
  EXPECT_EQ(right[5], 0.0);
  EXPECT_EQ(right[6], 0.0);
  EXPECT_EQ(right[7], 0.0);
  const auto left = emulateProximity({1.0, kBody + gap, kPi}, kBody, arena, {}, m);
  EXPECT_NEAR(left[5], curve(gap), 1e-9);
  EXPECT_EQ(left[2], 0.0);
  EXPECT_EQ(left[0], 0.0);
  EXPECT_EQ(left[1], 0.0);
  // Turned by 90 degrees (heading +y) the robot has the bottom wall behind: IR3 and IR4 see it alike.
  const auto behind = emulateProximity({1.0, kBody + gap, kPi / 2}, kBody, arena, {}, m);
  EXPECT_NEAR(behind[3], behind[4], 1e-9);
  EXPECT_GT(behind[3], 0.0);
  EXPECT_EQ(behind[0], 0.0);
  EXPECT_EQ(behind[7], 0.0);
}

TEST(Proximity, AnotherRobotInFront) {
  const ProximityModel m;
  const Arena arena = emptyArena();
  // IR7 square to another robot whose body touches the sensor, then 15 mm away.
  const Pose2D me{1.0, 0.75, headingFacing(7, 0.0)};
  const Vec2 sensor = toWorld(me, epuckProximitySensorPosition(7, kBody));
  for (double gap : {0.0, 0.015}) {
    const auto r = emulateProximity(me, kBody, arena, {{sensor + Vec2{kBody + gap, 0.0}, kBody}}, m);
    EXPECT_NEAR(r[7], curve(gap), 1e-9) << "gap " << gap;
    EXPECT_EQ(r[3], 0.0);
    EXPECT_EQ(r[4], 0.0);
  }
  // Bodies touching head on: the two front sensors read the same, strongly.
  const auto r = emulateProximity({1.0, 0.75, 0.0}, kBody, arena, {{{1.0 + 2 * kBody, 0.75}, kBody}}, m);
  EXPECT_NEAR(r[0], r[7], 1e-9);
  EXPECT_GT(r[0], curve(0.005));
  EXPECT_EQ(r[2], 0.0);
  EXPECT_EQ(r[3], 0.0);
}

TEST(Proximity, CircleAndPolygonObstacles) {
  const ProximityModel m;
  const double gap = 0.008;
  // A circle obstacle square to IR1.
  const Pose2D me{1.0, 0.75, headingFacing(1, 0.3)};
  const Vec2 s1 = toWorld(me, epuckProximitySensorPosition(1, kBody));
  Arena circle = emptyArena();
  circle.obstacles.emplace_back(CircleObstacle{s1 + headingVector(0.3) * (0.05 + gap), 0.05});
  EXPECT_NEAR(emulateProximity(me, kBody, circle, {}, m)[1], curve(gap), 1e-9);
  // A square polygon whose face is square to IR6 (pointing +y).
  const Pose2D me6{1.0, 0.75, headingFacing(6, kPi / 2)};
  const Vec2 s6 = toWorld(me6, epuckProximitySensorPosition(6, kBody));
  Arena poly = emptyArena();
  const double y0 = s6.y + gap;
  poly.obstacles.emplace_back(
      PolygonObstacle{Polygon{{{s6.x - 0.1, y0}, {s6.x + 0.1, y0}, {s6.x + 0.1, y0 + 0.1}, {s6.x - 0.1, y0 + 0.1}}}});
  const auto r = emulateProximity(me6, kBody, poly, {}, m);
  EXPECT_NEAR(r[6], curve(gap), 1e-9);
  EXPECT_EQ(r[2], 0.0);
  // A sensor inside an obstacle (robots overlapping it) reads contact.
  Arena inside = emptyArena();
  inside.obstacles.emplace_back(CircleObstacle{s1, 0.01});
  EXPECT_NEAR(emulateProximity(me, kBody, inside, {}, m)[1], 3500.0, 1e-9);
}

TEST(Proximity, NothingWithinTenCentimetresReadsExactlyZero) {
  const ProximityModel m;
  Arena arena = emptyArena();
  const Vec2 c{1.0, 0.75};
  std::vector<ProximityTarget> ring;
  for (int k = 0; k < 12; ++k) {
    const Vec2 dir = headingVector(k * kTwoPi / 12);
    ring.push_back({c + dir * (kBody + 0.10 + kBody), kBody});
  }
  arena.obstacles.emplace_back(CircleObstacle{{1.0, 0.75 + kBody + 0.1 + 0.2}, 0.2});
  arena.obstacles.emplace_back(PolygonObstacle{Polygon{{{0.8, 0.3}, {1.2, 0.3}, {1.0, 0.75 - kBody - 0.1}}}});
  for (double theta : {0.0, 0.4, 2.0, -1.1}) {
    const auto r = emulateProximity({c.x, c.y, theta}, kBody, arena, ring, m);
    for (std::size_t i = 0; i < r.size(); ++i) {
      EXPECT_EQ(r[i], 0.0) << "IR" << i << " theta " << theta;
    }
  }
  // Also just beyond the range (61 mm) from every surface.
  const auto r = emulateProximity({2.0 - kBody - 0.061, 0.75, 0.0}, kBody, emptyArena(), {}, m);
  for (double v : r) EXPECT_EQ(v, 0.0);
}

TEST(Proximity, ReadingsFallMonotonicallyWithDistance) {
  const ProximityModel m;
  Arena arena = emptyArena();
  arena.obstacles.emplace_back(CircleObstacle{{1.0, 0.75}, 0.1});
  for (double theta : {0.0, 0.7, kPi, 2.5}) {
    ProximityReadings prev{};
    prev.fill(std::numeric_limits<double>::infinity());
    for (int k = 0; k <= 80; ++k) {
      // Moving away from the wall at x = 2 (robot between the wall and the circle, far from both).
      const double gap = 0.001 * k;
      const auto r = emulateProximity({2.0 - kBody - gap, 0.75, theta}, kBody, arena, {}, m);
      for (std::size_t i = 0; i < r.size(); ++i) {
        EXPECT_LE(r[i], prev[i] + 1e-9) << "IR" << i << " gap " << gap << " theta " << theta;
      }
      prev = r;
    }
    EXPECT_EQ(*std::max_element(prev.begin(), prev.end()), 0.0);
  }
  // Strictly on the square sensor while in range.
  double last = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 60; ++k) {
    const Pose2D p{1.1 + kBody + 0.001 * k, 0.75, headingFacing(3, kPi)};
    const double r = emulateProximity(p, kBody, arena, {}, m)[3];
    EXPECT_LT(r, last);
    EXPECT_NEAR(r, curve(0.001 * k), 1e-9);
    last = r;
  }
}

/// The scene mirrored about the line y = H/2 (an arena mirrored onto itself).
Vec2 mirror(Vec2 p, double h) {
  return {p.x, h - p.y};
}

struct Scene {
  Arena arena;
  std::vector<ProximityTarget> others;
};

Scene randomScene(std::mt19937_64& rng, Vec2 around) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scene s;
  s.arena = Arena{0.4, 0.3, {}};
  for (int k = 0; k < 3; ++k) {
    const Vec2 c = around + Vec2{u(rng), u(rng)} * 0.09;
    if (distance(c, around) > kBody + 0.035) {
      s.others.push_back({c, 0.03});
    }
  }
  const Vec2 oc = around + Vec2{u(rng), u(rng)} * 0.12;
  if (distance(oc, around) > kBody + 0.045) {
    s.arena.obstacles.emplace_back(CircleObstacle{oc, 0.04});
  }
  const Vec2 pc = around + Vec2{u(rng), u(rng)} * 0.12;
  Polygon tri = regularPolygon(pc, 0.03, 3, u(rng));
  if (distanceToBoundary(tri, around) > kBody + 0.002 && !contains(tri, around)) {
    s.arena.obstacles.emplace_back(PolygonObstacle{tri});
  }
  return s;
}

Scene mirrored(const Scene& s) {
  Scene m = s;
  const double h = s.arena.height_m;
  for (auto& t : m.others) t.center_m = mirror(t.center_m, h);
  for (auto& o : m.arena.obstacles) {
    if (auto* c = std::get_if<CircleObstacle>(&o)) {
      c->center_m = mirror(c->center_m, h);
    } else {
      for (auto& v : std::get<PolygonObstacle>(o).polygon.vertices) v = mirror(v, h);
    }
  }
  return m;
}

TEST(Proximity, MirroredSceneSwapsIrIWithIr7MinusI) {
  const ProximityModel m;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int lit = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Vec2 at{0.2 + 0.12 * u(rng), 0.15 + 0.09 * u(rng)};
    const Pose2D pose{at.x, at.y, kPi * u(rng)};
    const Scene s = randomScene(rng, at);
    const Scene ms = mirrored(s);
    const Pose2D mpose{pose.x_m, s.arena.height_m - pose.y_m, -pose.theta_rad};
    const auto r = emulateProximity(pose, kBody, s.arena, s.others, m);
    const auto mr = emulateProximity(mpose, kBody, ms.arena, ms.others, m);
    for (std::size_t i = 0; i < r.size(); ++i) {
      EXPECT_NEAR(r[i], mr[7 - i], 1e-6) << "trial " << trial << " IR" << i;
      lit += r[i] > 0.0 ? 1 : 0;
    }
  }
  EXPECT_GT(lit, 200);  // the scenes do light sensors
}

/// Reference hit distance by sphere tracing the scene's signed distance (Arena's own distance
/// functions), independent of the ray-surface intersections under test.
double sphereTrace(Vec2 o, Vec2 d, const Scene& s, double max_t) {
  const auto sdf = [&](Vec2 p) {
    double v = std::min(s.arena.distanceToWalls(p), s.arena.distanceToObstacles(p));
    for (const auto& t : s.others) v = std::min(v, distance(p, t.center_m) - t.radius_m);
    return v;
  };
  double t = 0.0;
  for (int k = 0; k < 100000 && t < max_t; ++k) {
    const double v = sdf(o + d * t);
    if (v < 1e-12) return t;
    t += v;
  }
  return std::numeric_limits<double>::infinity();
}

TEST(Proximity, AgreesWithSphereTracingTheScene) {
  ProximityModel m;
  m.rays = 7;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int lit = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const Vec2 at{0.2 + 0.12 * u(rng), 0.15 + 0.09 * u(rng)};
    const Pose2D pose{at.x, at.y, kPi * u(rng)};
    const Scene s = randomScene(rng, at);
    const auto r = emulateProximity(pose, kBody, s.arena, s.others, m);
    for (std::size_t i = 0; i < r.size(); ++i) {
      const Vec2 o = toWorld(pose, epuckProximitySensorPosition(i, kBody));
      double expected = 0.0;
      for (int k = 0; k < m.rays; ++k) {
        const double a = m.rayAngle(k);
        const double t = sphereTrace(o, headingVector(pose.theta_rad + kEpuckProximityAxes_rad[i] + a), s, 0.07);
        expected = std::max(expected, m.sensitivity(a) * curve(t));
      }
      EXPECT_NEAR(r[i], expected, 1e-3) << "trial " << trial << " IR" << i;
      lit += expected > 0.0 ? 1 : 0;
    }
  }
  EXPECT_GT(lit, 150);
}

TEST(Proximity, GroupEmulationMatchesEachRobotSeeingEveryOther) {
  const ProximityModel m;
  Arena arena = emptyArena();
  arena.obstacles.emplace_back(CircleObstacle{{0.5, 0.5}, 0.05});
  std::vector<ProximityBody> bodies;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> x(0.04, 0.7), a(-kPi, kPi);
  while (bodies.size() < 12) {
    const Pose2D p{x(rng), x(rng), a(rng)};
    bool clear = arena.distanceToObstacles(p.position()) > kBody;
    for (const auto& b : bodies) clear = clear && distance(b.pose.position(), p.position()) > 2 * kBody;
    if (clear) bodies.push_back({p, kBody});
  }
  const auto group = emulateGroupProximity(bodies, arena, m);
  ASSERT_EQ(group.size(), bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    std::vector<ProximityTarget> all;
    for (std::size_t j = 0; j < bodies.size(); ++j) {
      if (j != i) all.push_back({bodies[j].pose.position(), bodies[j].radius_m});
    }
    const auto expected = emulateProximity(bodies[i].pose, kBody, arena, all, m);
    for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_EQ(group[i][k], expected[k]);
  }
}

TEST(Proximity, OneRayIsTheAxisAlone) {
  ProximityModel m;
  m.rays = 1;
  // Head on at a wall, IR0's axis meets it at 0.30 rad: d = gap' / cos(0.30) from the sensor.
  const Pose2D p{2.0 - kBody - 0.01, 0.75, 0.0};
  const Vec2 s0 = toWorld(p, epuckProximitySensorPosition(0, kBody));
  const auto r = emulateProximity(p, kBody, emptyArena(), {}, m);
  EXPECT_NEAR(r[0], curve((2.0 - s0.x) / std::cos(0.30)), 1e-9);
}

TEST(ProximityNoise, DeterministicClampedAndOfTheRequestedSpread) {
  ProximityModel m;
  ProximityReadings base{};
  base.fill(1000.0);
  base[0] = 0.0;
  base[7] = 4090.0;
  std::mt19937_64 a(5), b(5);
  auto ra = base, rb = base;
  addProximityNoise(ra, m, a);  // sigma 0: untouched, rng unused
  EXPECT_EQ(ra, base);
  EXPECT_EQ(a(), b());
  m.noise_sigma = 20.0;
  double sum = 0, sum2 = 0;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    ra = base;
    rb = base;
    addProximityNoise(ra, m, a);
    addProximityNoise(rb, m, b);
    EXPECT_EQ(ra, rb);
    EXPECT_GE(ra[0], 0.0);
    EXPECT_LE(ra[7], kMaxProximityReading);
    sum += ra[3] - 1000.0;
    sum2 += (ra[3] - 1000.0) * (ra[3] - 1000.0);
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 2.0);  // 4.5 standard errors
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), 20.0, 1.5);
}

TEST(ProximityFirmware, RoundsAndClamps) {
  const ProximityReadings r{0.4, 0.6, 1234.5, 5000.0, -3.0, 4095.0, 17.49, std::nan("")};
  const std::array<std::int16_t, 8> expected{0, 1, 1235, 4095, 0, 4095, 17, 0};
  EXPECT_EQ(toFirmwareReadings(r), expected);
}

ProximityModel fromJson(const std::string& text) {
  const auto doc = JsonDocument::parse(text, "scenario.json");
  return proximityModelFromJson(doc.root().at("proximity"));
}

TEST(ProximityJson, ReadsEveryFieldWithDefaults) {
  const auto d = fromJson(R"({"proximity": {}})");
  EXPECT_TRUE(d.enabled);
  EXPECT_EQ(d.rays, 5);
  EXPECT_EQ(d.noise_sigma, 0.0);
  const auto m = fromJson(
      R"({"proximity": {"enabled": false, "contact_reading": 3800, "decay_length_m": 0.008, "range_m": 0.05,
          "half_aperture_rad": 0.5, "rays": 3, "noise_sigma": 12}})");
  EXPECT_FALSE(m.enabled);
  EXPECT_EQ(m.contact_reading, 3800.0);
  EXPECT_EQ(m.decay_length_m, 0.008);
  EXPECT_EQ(m.range_m, 0.05);
  EXPECT_EQ(m.half_aperture_rad, 0.5);
  EXPECT_EQ(m.rays, 3);
  EXPECT_EQ(m.noise_sigma, 12.0);
  EXPECT_NEAR(m.response(0.01), curve(0.01, 3800, 0.008, 0.05), 1e-9);
}

TEST(ProximityJson, ErrorsNameTheField) {
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"noise": 1}})"), ConfigError, "/proximity");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"noise": 1}})"), ConfigError, "noise");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"rays": 4}})"), ConfigError, "/proximity/rays");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"rays": 0}})"), ConfigError, "/proximity/rays");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"noise_sigma": -1}})"), ConfigError, "/proximity/noise_sigma");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"contact_reading": 5000}})"), ConfigError,
                              "/proximity/contact_reading");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"range_m": 0}})"), ConfigError, "/proximity/range_m");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"enabled": 1}})"), ConfigError, "/proximity/enabled");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": {"half_aperture_rad": 2}})"), ConfigError,
                              "/proximity/half_aperture_rad");
  MOREPUCKS_EXPECT_THROW_WITH(fromJson(R"({"proximity": [1]})"), ConfigError, "/proximity");
}

}  // namespace
}  // namespace morepucks::sim
