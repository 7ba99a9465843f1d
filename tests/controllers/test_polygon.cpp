// SPDX-License-Identifier: GPL-3.0-or-later
// Thesis §3.2: the polygon potentials, the bijective shape transformation and polygon_apf in closed
// loop on double integrators and e-pucks.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "polygon/polygon_potentials.hpp"
#include "polygon/shape_transform.hpp"
#include "support/test_support.hpp"

namespace morepucks {
namespace {

using controllers::polygon::PolygonGains;
using controllers::polygon::PolygonGoal;
using controllers::polygon::ShapeTransform;

Vec2 polar(Vec2 c, double r, double a) {
  return {c.x + r * std::cos(a), c.y + r * std::sin(a)};
}

std::vector<Vec2> pairsToPoints(const std::vector<double>& xy, Vec2 shift) {
  std::vector<Vec2> out;
  for (std::size_t k = 0; k + 1 < xy.size(); k += 2) {
    out.push_back(shift + Vec2{xy[k], xy[k + 1]});
  }
  return out;
}

// Largest distance from a point of one set to the other set (Hausdorff).
double hausdorff(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  auto one = [](const std::vector<Vec2>& p, const std::vector<Vec2>& q) {
    double worst = 0.0;
    for (const Vec2& x : p) {
      double best = 1e9;
      for (const Vec2& y : q) best = std::min(best, distance(x, y));
      worst = std::max(worst, best);
    }
    return worst;
  };
  return std::max(one(a, b), one(b, a));
}

std::vector<Vec2> positions(const sim::Simulator& sim) {
  std::vector<Vec2> out;
  for (const auto& r : sim.robots()) {
    if (r.active) out.push_back(r.body.pose().position());
  }
  return out;
}

double lastDiagnostic(const sim::SimRobot& r, const std::string& name) {
  for (const auto& d : r.diagnostics) {
    if (d.name == name) return d.value;
  }
  ADD_FAILURE() << "no diagnostic " << name;
  return std::nan("");
}

nlohmann::json shipped(const std::string& name) {
  return nlohmann::json::parse(test::readFile(test::sourcePath("config/scenarios/thesis/" + name)));
}

sim::Scenario scenarioOf(const nlohmann::json& doc, std::uint64_t seed) {
  return sim::parseScenario(doc.dump(), "test", seed);
}

// ---------------------------------------------------------------- potentials

TEST(PolygonPotentials, OrientationRegionMeetsTheCircumcircleOneSideApart) {
  for (std::size_t n = 2; n <= 12; ++n) {  // n = 2: a segment of length L = 2R
    const PolygonGoal g{{1.0, 0.75}, 0.3, 0.4, n};
    const double R = g.circumradius_m();
    // Eq. 3.2 against the vertices of a regular polygon built elsewhere.
    if (n >= 3) {
      const auto poly = regularPolygon(g.center_m, R, static_cast<int>(n));
      EXPECT_NEAR(distance(poly.vertices[0], poly.vertices[1]), 0.3, 1e-12) << n;
    } else {
      EXPECT_NEAR(2.0 * R, 0.3, 1e-12);
    }
    // Circle-circle intersection of |x - x*| = L* with |x - x_c| = R: the two points are L apart
    // (the definition of L* before Eq. 3.17), and x_1 is one of them.
    const double d = R, r = g.orientationRadius_m();
    const double along = (r * r - R * R + d * d) / (2.0 * d);
    const double h = std::sqrt(r * r - along * along);
    EXPECT_NEAR(2.0 * h, 0.3, 1e-12) << n;
    EXPECT_NEAR(distance(g.borderPoint(), g.vertexTarget()), r, 1e-12) << n;
    EXPECT_NEAR(distance(g.borderPoint(), g.center_m), R, 1e-12) << n;
    EXPECT_TRUE(g.inOrientationRegion(g.borderPoint()));
    // Just past x_2 (the border point S* leaves out) and just inside x_1.
    const double step = kPi / static_cast<double>(n);
    EXPECT_FALSE(g.inOrientationRegion(polar(g.center_m, R, 0.4 - step - 1e-6))) << n;
    EXPECT_TRUE(g.inOrientationRegion(polar(g.center_m, R, 0.4 + step - 1e-6))) << n;
  }
}

TEST(PolygonPotentials, ForcesAreTheNegativeGradientOfTheEnergy) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.6, 1.4);
  const PolygonGains k;
  for (int trial = 0; trial < 100; ++trial) {
    const std::size_t n = trial % 2 == 0 ? 5 : 2;  // n = 2: the pair term of the diameter guard
    const PolygonGoal g{{1.0, 0.75}, 0.3, 0.0, n};
    std::vector<Vec2> x(n), v(n);
    for (auto& p : x) p = {u(rng), u(rng) - 0.25};
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (std::abs(distance(x[i], g.vertexTarget()) - g.orientationRadius_m()) < 1e-4) continue;
      Vec2 f = controllers::polygon::centreForce(x[i], g, k.kc) + controllers::polygon::orientationForce(x[i], g, k.ko);
      for (std::size_t j = 0; j < x.size(); ++j) {
        if (j != i) f += controllers::polygon::pairForce(x[i], x[j], g, k.ka);
      }
      const double h = 1e-6;
      Vec2 grad;
      for (int axis = 0; axis < 2; ++axis) {
        auto plus = x, minus = x;
        (axis == 0 ? plus[i].x : plus[i].y) += h;
        (axis == 0 ? minus[i].x : minus[i].y) -= h;
        const double dv =
            (controllers::polygon::totalEnergy(plus, v, g, k) - controllers::polygon::totalEnergy(minus, v, g, k)) /
            (2.0 * h);
        (axis == 0 ? grad.x : grad.y) = dv;
      }
      EXPECT_NEAR(f.x, -grad.x, 1e-4);
      EXPECT_NEAR(f.y, -grad.y, 1e-4);
    }
  }
}

TEST(PolygonPotentials, FormedNeedsTheShapeAndTheOrientation) {
  const PolygonGoal g{{1.0, 0.75}, 0.3, 0.0, 5};
  std::vector<Vec2> x;
  for (int k = 0; k < 5; ++k) x.push_back(polar(g.center_m, g.circumradius_m(), kTwoPi * k / 5.0));
  std::shuffle(x.begin(), x.end(), std::mt19937(1));
  EXPECT_TRUE(controllers::polygon::polygonFormed(x, g, 0.01));
  auto rotated = x;
  for (auto& p : rotated) p = g.center_m + rotate(p - g.center_m, 0.2);
  EXPECT_TRUE(controllers::polygon::polygonShaped(rotated, g, 0.01));
  EXPECT_FALSE(controllers::polygon::polygonFormed(rotated, g, 0.01));
  auto off = x;
  off[2] = g.center_m + (off[2] - g.center_m) * 1.06;  // 1.5 cm outwards
  EXPECT_FALSE(controllers::polygon::polygonShaped(off, g, 0.01));
}

TEST(PolygonPotentials, UnevenSpacingOnTheCircleIsNotFormed) {
  // Every agent on the circumcircle and one at x*, but the sides (chords 2R sin(gap/2)) differ from L.
  const PolygonGoal g{{1.0, 0.75}, 0.3, 0.0, 5};
  const double R = g.circumradius_m();
  std::vector<Vec2> x;
  for (double deg : {0.0, 60.0, 150.0, 220.0, 290.0}) x.push_back(polar(g.center_m, R, degToRad(deg)));
  EXPECT_GT(std::abs(2.0 * R * std::sin(degToRad(30.0)) - 0.3), 0.01);
  EXPECT_FALSE(controllers::polygon::polygonShaped(x, g, 0.01));
  EXPECT_FALSE(controllers::polygon::polygonFormed(x, g, 0.01));
  // The same agents evenly spaced (72 degrees) are formed: only the spacing was wrong.
  for (int k = 0; k < 5; ++k) x[static_cast<std::size_t>(k)] = polar(g.center_m, R, degToRad(72.0 * k));
  EXPECT_TRUE(controllers::polygon::polygonFormed(x, g, 0.01));
}

// ---------------------------------------------------------------- transformation

std::vector<Vec2> arrowPlaces() {
  return pairsToPoints(shipped("shape-arrow.json")["defaults"]["controller"]["params"]["offsets_m"], {1.0, 0.75});
}

std::vector<Vec2> linePlaces() {
  std::vector<Vec2> p;
  for (int k = 0; k < 7; ++k) p.push_back({0.7 + 0.1 * k, 0.75});
  return p;
}

std::vector<Vec2> irregularPlaces() {
  return {{0.8, 0.6}, {1.25, 0.62}, {1.1, 0.95}, {0.72, 1.02}, {1.32, 0.85}, {0.95, 0.78}};
}

void checkRoundTrip(const ShapeTransform& T) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::size_t n = T.vertices().size();
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_NEAR(distance(T.toShape(T.vertices()[k]), T.places()[k]), 0.0, 1e-12);
    EXPECT_NEAR(distance(T.toPolygon(T.places()[k]), T.vertices()[k]), 0.0, 1e-12);
  }
  std::vector<int> hits(T.zoneCount(), 0);
  for (int trial = 0; trial < 4000; ++trial) {
    // Random points all around x_c at up to twice the polygon's radius.
    const Vec2 uv = polar(T.center(), 2.0 * T.radius_m() * unit(rng), kTwoPi * unit(rng));
    const std::size_t zone = T.zoneOfPolygonPoint(uv);
    ++hits[zone];
    const Vec2 wz = T.toShape(uv);
    EXPECT_LT(distance(T.toPolygon(wz), uv), 1e-9);
    EXPECT_EQ(T.zoneOfShapePoint(wz), zone) << "zone k maps into zone k";
    const Vec2 back = polar(T.center(), 0.5 * unit(rng), kTwoPi * unit(rng));
    EXPECT_LT(distance(T.toShape(T.toPolygon(back)), back), 1e-9);
  }
  for (std::size_t z = 0; z < hits.size(); ++z) EXPECT_GT(hits[z], 0) << "zone " << z << " sampled";
  // Continuity across every ray: points 1e-9 rad on either side map 1e-8 m apart at most.
  for (std::size_t k = 0; k < n; ++k) {
    const double a = std::atan2(T.vertices()[k].y - T.center().y, T.vertices()[k].x - T.center().x);
    const Vec2 p = T.toShape(polar(T.center(), 0.7 * T.radius_m(), a - 1e-9));
    const Vec2 q = T.toShape(polar(T.center(), 0.7 * T.radius_m(), a + 1e-9));
    EXPECT_LT(distance(p, q), 1e-8);
  }
}

double smallestSineAt(const std::vector<Vec2>& places, Vec2 c) {
  double best = 1.0;
  for (std::size_t i = 0; i < places.size(); ++i) {
    for (std::size_t j = i + 1; j < places.size(); ++j) {
      const double ai = std::atan2(places[i].y - c.y, places[i].x - c.x);
      const double aj = std::atan2(places[j].y - c.y, places[j].x - c.x);
      best = std::min(best, std::abs(std::sin(ai - aj)));
    }
  }
  return best;
}

TEST(ShapeTransform, InverseOfForwardIsTheIdentityInEveryZone) {
  for (const auto& places : {arrowPlaces(), linePlaces(), irregularPlaces()}) {
    const Vec2 c = ShapeTransform::chooseCenter(places);
    EXPECT_GE(smallestSineAt(places, c), 0.099) << "no two places collinear with x'_c (Prop. 3.2)";
    const ShapeTransform T(places, c, 0.25);
    checkRoundTrip(T);
  }
}

TEST(ShapeTransform, AZoneWiderThanPiIsSplit) {
  // Places on a 150-degree fan: the zone closing the fan spans 210 degrees.
  std::vector<Vec2> fan;
  for (int k = 0; k < 6; ++k) fan.push_back(polar({1.0, 0.75}, 0.2 + 0.03 * k, degToRad(30.0 * k)));
  const ShapeTransform T(fan, {1.0, 0.75}, 0.25);
  EXPECT_TRUE(T.split());
  EXPECT_EQ(T.zoneCount(), 7u);
  checkRoundTrip(T);
  // The auxiliary rays lie in the middle of the wide zone in (w, z) and at alpha_h + pi/n in (u, v)
  // (Eqs. 3.35-3.36): the image of the ray at +pi/n from the last vertex has the mid angle.
  const double last = std::atan2(T.vertices().back().y - 0.75, T.vertices().back().x - 1.0);
  const Vec2 img = T.toShape(polar({1.0, 0.75}, 0.25, last + kPi / 6.0));
  EXPECT_NEAR(std::remainder(std::atan2(img.y - 0.75, img.x - 1.0) - degToRad(150.0 + 105.0), kTwoPi), 0.0, 1e-9);
  // A line seen from an internal point off it, and two places, split too.
  EXPECT_TRUE(ShapeTransform(linePlaces(), ShapeTransform::chooseCenter(linePlaces()), 0.25).split());
  const std::vector<Vec2> two{{0.9, 0.7}, {1.2, 0.8}};
  const ShapeTransform T2(two, ShapeTransform::chooseCenter(two), 0.2);
  EXPECT_EQ(T2.zoneCount(), 4u);
  checkRoundTrip(T2);
}

TEST(ShapeTransform, RefusesPlacesCollinearWithTheCentre) {
  MOREPUCKS_EXPECT_THROW_WITH(ShapeTransform({{1.0, 0.5}, {1.0, 0.6}, {0.5, 0.5}}, {1.0, 0.4}, 0.2), ParameterError,
                              "collinear");
}

// ---------------------------------------------------------------- closed loop

// Every agent at R from x_c and one at each vertex of the polygon oriented by x* (to tol).
void expectPolygon(const std::vector<Vec2>& x, Vec2 c, double side, double tol) {
  const std::size_t n = x.size();
  const double R = n == 1 ? 0.0 : side / (2.0 * std::sin(kPi / static_cast<double>(n)));
  std::vector<Vec2> vertices;
  for (std::size_t k = 0; k < n; ++k) vertices.push_back(polar(c, R, kTwoPi * k / static_cast<double>(n)));
  EXPECT_LT(hausdorff(x, vertices), tol);
}

TEST(PolygonApf, ShippedPentagonFormsWithinTwentySeconds) {
  const auto doc = shipped("polygon-5.json");
  for (std::uint64_t seed : {1u, 11u, 34u}) {
    sim::Simulator sim(scenarioOf(doc, seed));
    sim.runUntil(30.0);
    expectPolygon(positions(sim), {1.0, 0.75}, 0.3, 0.01);
    EXPECT_EQ(lastDiagnostic(sim.robots()[0], "formed"), 1.0) << seed;
    EXPECT_LT(lastDiagnostic(sim.robots()[0], "formed_at_s"), 20.0) << seed;
    const auto& r = sim.robots()[3];  // its target (drawn in the live view) is the vertex it took
    EXPECT_LT(distance({lastDiagnostic(r, "target_x_m"), lastDiagnostic(r, "target_y_m")}, r.body.pose().position()),
              0.01);
  }
}

TEST(PolygonApf, TheThesisOrientationTermCanDeformThePolygon) {
  // The faithful law (f_o on every agent in S*) with the thesis's gains: seed 11 ends at rest with
  // two agents inside S*, pulled towards x* and held apart by the repulsion.
  auto doc = shipped("polygon-5.json");
  doc["defaults"]["controller"]["params"]["orientation"] = "all";
  sim::Simulator sim(scenarioOf(doc, 11));
  sim.runUntil(30.0);
  const PolygonGoal g{{1.0, 0.75}, 0.3, 0.0, 5};
  int inside = 0;
  for (const Vec2& p : positions(sim)) inside += distance(p, g.vertexTarget()) < g.orientationRadius_m() ? 1 : 0;
  EXPECT_EQ(inside, 2);
  EXPECT_EQ(lastDiagnostic(sim.robots()[0], "formed"), 0.0);
  for (const auto& r : sim.robots()) EXPECT_LT(norm(r.body.twist().linear()), 1e-4) << "an equilibrium";
}

// V along a run without the perturbation: for `all` the energy of Eq. 3.8 with every V_oi (a
// gradient law), for `nearest` its centre, pair and kinetic terms plus K_o/2 min(d_min, L*)^2 with
// d_min the distance to x* of the agent nearest it (the potential whose gradient is f_o on that
// agent only, while it is in S*).
void expectEnergyDecreases(const std::string& orientation, std::uint64_t seed) {
  auto doc = shipped("polygon-5.json");
  auto& p = doc["defaults"]["controller"]["params"];
  p["orientation"] = orientation;
  p["perturbation_m_s2"] = 0.0;
  doc["control_period_s"] = 0.001;
  const auto s = scenarioOf(doc, seed);
  sim::Simulator sim(s);
  const PolygonGoal g{{1.0, 0.75}, 0.3, 0.0, 5};
  const PolygonGains k;
  auto energy = [&] {
    std::vector<Vec2> x, v;
    for (const auto& r : sim.robots()) {
      x.push_back(r.body.pose().position());
      v.push_back(r.body.twist().linear());
    }
    if (orientation == "all") return controllers::polygon::totalEnergy(x, v, g, k);
    PolygonGains no_o = k;
    no_o.ko = 0.0;
    double d_min = 1e9;
    for (const Vec2& q : x) d_min = std::min(d_min, distance(q, g.vertexTarget()));
    const double d = std::min(d_min, g.orientationRadius_m());
    return controllers::polygon::totalEnergy(x, v, g, no_o) + 0.5 * k.ko * d * d;
  };
  auto dissipation = [&] {  // b sum |v|^2
    double d = 0.0;
    for (const auto& r : sim.robots()) d += k.b * dot(r.body.twist().linear(), r.body.twist().linear());
    return d;
  };
  sim.step();  // the first tick has no velocity estimate yet
  const double v0 = energy();
  double prev = v0, worst_rise = 0.0, predicted = 0.0, d_prev = dissipation();
  while (sim.time_s() < 10.0) {
    sim.step();
    const double e = energy();
    const double d = dissipation();
    predicted += 0.5 * (d + d_prev) * s.dt_s;  // Eq. 3.11 integrated (trapezoid)
    worst_rise = std::max(worst_rise, e - prev);
    prev = e;
    d_prev = d;
  }
  EXPECT_GT(v0, 1.0) << orientation;
  EXPECT_LT(prev, 0.5 * v0) << orientation;
  // The sampled law (held 1 ms, velocity from the last two poses) lets V rise by at most 1e-4 of its
  // start in one step, and the total decrease matches the integral of b |v|^2 to 2 %.
  EXPECT_LT(worst_rise, 1e-4 * v0) << orientation;
  EXPECT_NEAR(v0 - prev, predicted, 0.02 * predicted) << orientation;
}

TEST(PolygonApf, EnergyDoesNotIncreaseWithoutThePerturbation) {
  expectEnergyDecreases("all", 5);
  expectEnergyDecreases("nearest", 5);
}

TEST(PolygonApf, GatedOrientationFormsWhereTheThesisLawDeforms) {
  auto doc = shipped("polygon-5.json");
  doc["defaults"]["controller"]["params"]["orientation"] = "gated";
  sim::Simulator sim(scenarioOf(doc, 11));
  sim.runUntil(30.0);
  expectPolygon(positions(sim), {1.0, 0.75}, 0.3, 0.01);
  for (const auto& r : sim.robots()) EXPECT_EQ(lastDiagnostic(r, "formed"), 1.0);
}

TEST(PolygonApf, ARotatedPentagonStaysWithoutOrientationAndTurnsOnceGated) {
  // At rest on the vertices of the pentagon turned by 0.3 rad: no centre force (on the circle), no
  // repulsion (sides exactly L), so only f_o can turn it.
  const PolygonGoal g{{1.0, 0.75}, 0.3, 0.0, 5};
  auto doc = shipped("polygon-5.json");
  doc.erase("random_start");
  doc["robots"] = nlohmann::json::array();
  std::vector<Vec2> start;
  for (int k = 0; k < 5; ++k) {
    start.push_back(polar(g.center_m, g.circumradius_m(), 0.3 + kTwoPi * k / 5.0));
    doc["robots"].push_back({{"id", k + 1}, {"pose", {start.back().x, start.back().y, 0.0}}});
  }
  for (const std::string mode : {"off", "gated"}) {
    doc["defaults"]["controller"]["params"]["orientation"] = mode;
    sim::Simulator sim(scenarioOf(doc, 1));
    sim.runUntil(20.0);
    if (mode == "off") {
      EXPECT_LT(hausdorff(positions(sim), start), 1e-6) << "off: nothing turns it";
      EXPECT_EQ(lastDiagnostic(sim.robots()[0], "formed"), 0.0);
    } else {
      expectPolygon(positions(sim), g.center_m, 0.3, 0.01);
      EXPECT_EQ(lastDiagnostic(sim.robots()[0], "formed"), 1.0);
    }
  }
}

TEST(PolygonApf, TheGroupSizeFollowsTheActiveRobots) {
  // Five robots, one leaves at 8 s: the four left make the square of side L.
  auto doc = shipped("polygon-5.json");
  doc["random_start"] =
      nlohmann::json::array({{{"count", 4}, {"min_separation_m", 0.05}, {"margin_m", 0.05}},
                             {{"count", 1}, {"min_separation_m", 0.05}, {"margin_m", 0.05}, {"active_until_s", 8.0}}});
  sim::Simulator sim(scenarioOf(doc, 2));
  sim.runUntil(30.0);
  ASSERT_EQ(positions(sim).size(), 4u);
  expectPolygon(positions(sim), {1.0, 0.75}, 0.3, 0.01);
}

TEST(PolygonApf, ARobotJoiningTurnsTheSquareIntoThePentagon) {
  // Four robots from the start, a fifth joins at 12 s: the square of side L, then the pentagon.
  auto doc = shipped("polygon-5.json");
  doc["random_start"] =
      nlohmann::json::array({{{"count", 4}, {"min_separation_m", 0.05}, {"margin_m", 0.05}},
                             {{"count", 1}, {"min_separation_m", 0.05}, {"margin_m", 0.05}, {"active_from_s", 12.0}}});
  sim::Simulator sim(scenarioOf(doc, 4));
  sim.runUntil(11.9);
  ASSERT_EQ(positions(sim).size(), 4u);
  expectPolygon(positions(sim), {1.0, 0.75}, 0.3, 0.01);
  sim.runUntil(40.0);
  ASSERT_EQ(positions(sim).size(), 5u);
  expectPolygon(positions(sim), {1.0, 0.75}, 0.3, 0.01);
  for (const auto& r : sim.robots()) EXPECT_EQ(lastDiagnostic(r, "formed"), 1.0);
}

TEST(PolygonApf, OneRobotGoesToTheCentre) {
  auto doc = shipped("polygon-5.json");
  doc["random_start"]["count"] = 1;
  sim::Simulator one(scenarioOf(doc, 3));
  one.runUntil(30.0);
  EXPECT_LT(distance(positions(one)[0], {1.0, 0.75}), 1e-3) << "R = 0: the robot goes to x_c";
}

TEST(PolygonApf, TwoRobotsMakeADiameterThroughTheCentre) {
  // n = 2: a segment of length L = 2R through x_c, one end at x*. Without the diameter guard
  // (pairForce) seed 2 ended on the diameter perpendicular to x* (x_1 and x_2 of Eq. 3.18, neither
  // end inside S*), seeds 1 and 3-6 about 12 degrees off the diameter; a spring acting both ways
  // instead of the guard left them 5-13 degrees off.
  auto doc = shipped("polygon-5.json");
  doc["random_start"]["count"] = 2;
  const Vec2 c{1.0, 0.75};
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    sim::Simulator two(scenarioOf(doc, seed));
    two.runUntil(30.0);
    const auto x = positions(two);
    ASSERT_EQ(x.size(), 2u);
    const double gap = std::abs(
        std::remainder(std::atan2(x[0].y - c.y, x[0].x - c.x) - std::atan2(x[1].y - c.y, x[1].x - c.x), kTwoPi));
    EXPECT_NEAR(gap, kPi, degToRad(1.0)) << "seed " << seed;
    for (const Vec2& p : x) EXPECT_NEAR(distance(p, c), 0.15, 0.01) << seed;
    EXPECT_LT(std::min(distance(x[0], {1.15, 0.75}), distance(x[1], {1.15, 0.75})), 0.01) << seed;
    for (const auto& r : two.robots()) EXPECT_EQ(lastDiagnostic(r, "formed"), 1.0) << seed;
  }
}

nlohmann::json shapeScenario(const std::vector<Vec2>& places) {
  auto doc = shipped("shape-arrow.json");
  std::vector<double> xy;
  for (const Vec2& p : places) {
    xy.push_back(p.x - 1.0);
    xy.push_back(p.y - 0.75);
  }
  doc["defaults"]["controller"]["params"]["offsets_m"] = xy;
  doc["random_start"]["count"] = places.size();
  return doc;
}

TEST(PolygonApf, ArrowLineAndIrregularShapesAreReached) {
  for (const auto& places : {arrowPlaces(), linePlaces(), irregularPlaces()}) {
    sim::Simulator sim(scenarioOf(shapeScenario(places), 4));
    sim.runUntil(40.0);
    EXPECT_LT(hausdorff(positions(sim), places), 0.01) << places.size() << " places";
    EXPECT_EQ(lastDiagnostic(sim.robots()[0], "formed"), 1.0);
  }
}

TEST(PolygonApf, TheShapeIsKeptWhileItMoves) {
  auto doc = shipped("shape-arrow.json");
  auto& p = doc["defaults"]["controller"]["params"];
  p["velocity_x_m_s"] = 0.01;
  p["velocity_y_m_s"] = -0.005;
  p["move_from_s"] = 25.0;
  doc["duration_s"] = 45.0;
  sim::Simulator sim(scenarioOf(doc, 2));
  const auto places = arrowPlaces();
  for (double t : {25.0, 30.0, 35.0, 40.0, 45.0}) {
    sim.runUntil(t);
    const Vec2 moved{0.01 * (t - 25.0), -0.005 * (t - 25.0)};
    std::vector<Vec2> target;
    for (const Vec2& q : places) target.push_back(q + moved);
    EXPECT_LT(hausdorff(positions(sim), target), 0.01) << "t = " << t;
  }
}

TEST(PolygonApf, AGroupOfAnotherSizeThanThePlacesIsRefused) {
  auto doc = shipped("shape-arrow.json");
  doc["random_start"]["count"] = 6;
  try {
    scenarioOf(doc, 1);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/defaults/controller/params"), std::string::npos) << what;
    EXPECT_NE(what.find("offsets_m gives 7 places for a group of 6 robots"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
}

TEST(PolygonApf, EpucksOfTheShippedExperimentFormThePentagon) {
  // The experiment's robots and gains in the simulator (e-puck model, 20 Hz, virtual-velocity damping
  // 1 1/s as in the lab): the controlled points 3 cm ahead of the axles make the pentagon.
  const auto exp = nlohmann::json::parse(test::readFile(test::sourcePath("config/experiments/thesis-polygon.json")));
  nlohmann::json doc = {{"duration_s", 40.0},
                        {"control_period_s", 0.05},
                        {"channel", {{"sensing_range_m", 3.0}}},
                        {"defaults", {{"model", {{"type", "epuck"}, {"lookahead_m", 0.03}}}}},
                        {"robots", nlohmann::json::array()}};
  for (const auto& r : exp["robots"]) {
    doc["robots"].push_back({{"id", r["id"]}, {"pose", r["initial_pose"]}, {"controller", r["controller"]}});
  }
  sim::Simulator sim(scenarioOf(doc, 1));
  sim.runUntil(40.0);
  std::vector<Vec2> ahead;
  for (const auto& r : sim.robots()) {
    ahead.push_back(r.body.pose().position() + headingVector(r.body.pose().theta_rad) * 0.03);
  }
  expectPolygon(ahead, {1.0, 0.75}, 0.3, 0.01);
}

// Five agents on one ray from x_c, (1.0, 0.80 + 0.05 k): every force is along the ray.
nlohmann::json rayScenario(double perturbation_m_s2) {
  auto doc = shipped("polygon-5.json");
  doc.erase("random_start");
  doc["defaults"]["controller"]["params"]["perturbation_m_s2"] = perturbation_m_s2;
  doc["robots"] = nlohmann::json::array();
  for (int k = 0; k < 5; ++k) {
    doc["robots"].push_back({{"id", k + 1}, {"pose", {1.0, 0.80 + 0.05 * k, 0.0}}});
  }
  return doc;
}

TEST(PolygonApf, ThePerturbationBreaksAnAlignmentWithTheCentre) {
  sim::Simulator still(scenarioOf(rayScenario(0.0), 1));
  still.runUntil(30.0);
  for (const Vec2& p : positions(still)) EXPECT_NEAR(p.x, 1.0, 1e-9) << "no force leaves the ray";
  EXPECT_EQ(lastDiagnostic(still.robots()[0], "formed"), 0.0);
  sim::Simulator pushed(scenarioOf(rayScenario(0.05), 1));
  pushed.runUntil(30.0);
  expectPolygon(positions(pushed), {1.0, 0.75}, 0.3, 0.01);
  EXPECT_EQ(lastDiagnostic(pushed.robots()[0], "formed"), 1.0);
  EXPECT_LT(lastDiagnostic(pushed.robots()[0], "formed_at_s"), 20.0);
}

TEST(PolygonApf, ThePerturbationFollowsTheSeed) {
  auto at = [](std::uint64_t seed) {
    sim::Simulator sim(scenarioOf(rayScenario(0.05), seed));
    sim.runUntil(1.0);
    return positions(sim);
  };
  const auto a = at(1), again = at(1), other = at(2);
  double same = 0.0, apart = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    same = std::max(same, distance(a[i], again[i]));
    apart = std::max(apart, distance(a[i], other[i]));
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(apart, 1e-3);
}

// The command of a polygon_apf with only the perturbation on (every gain 0), for `self` among `others`.
Vec2 perturbationOnly(Vec2 self, const std::vector<Vec2>& others) {
  const auto& reg = control::ControllerRegistry::instance();
  auto f = reg.create(
      "polygon_apf",
      reg.resolve("polygon_apf",
                  {{"kc_1_s2", 0.0}, {"ka_1_s2", 0.0}, {"ko_1_s2", 0.0}, {"b_1_s", 0.0}, {"perturbation_m_s2", 0.05}}));
  control::ResetContext ctx;
  ctx.self = RobotId{1};
  for (std::size_t k = 0; k <= others.size(); ++k) ctx.group.push_back(RobotId{static_cast<int>(k + 1)});
  f->reset(ctx);
  control::ControlInput in;
  in.self = RobotId{1};
  in.pose = {self.x, self.y, 0.0};
  in.group_size = others.size() + 1;
  for (std::size_t k = 0; k < others.size(); ++k) {
    in.neighbours.push_back(
        {RobotId{static_cast<int>(k + 2)}, {others[k].x, others[k].y, 0.0}, {}, 0.0, distance(self, others[k])});
  }
  return f->step(in).command.planar;
}

TEST(PolygonApf, ThePerturbationFiresOnlyForAgentsOnTheSameSideOfTheCentre) {
  const Vec2 c{1.0, 0.75};
  // Same side, within L: pushed perpendicular to x - x_c with the configured magnitude.
  const Vec2 u = perturbationOnly(c + Vec2{0.1, 0.0}, {c + Vec2{0.2, 0.0}});
  EXPECT_NEAR(norm(u), 0.05, 1e-12);
  EXPECT_NEAR(u.x, 0.0, 1e-12);
  // Opposite sides (the n = 2 goal, the diameter): no push.
  EXPECT_EQ(norm(perturbationOnly(c + Vec2{0.1, 0.0}, {c - Vec2{0.1, 0.0}})), 0.0);
  EXPECT_EQ(norm(perturbationOnly(c + Vec2{0.15, 0.0}, {c - Vec2{0.1, 0.0}, c + Vec2{0.0, 0.3}})), 0.0);
  // One robot on its goal x_c: no push.
  EXPECT_EQ(norm(perturbationOnly(c, {})), 0.0);
}

}  // namespace
}  // namespace morepucks
