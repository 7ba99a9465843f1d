// SPDX-License-Identifier: GPL-3.0-or-later
// The safety filter: its QP against a brute-force search of the feasible set, the barrier it keeps,
// the identity on commands that are already safe, the least-violating command of an infeasible
// set, the right-hand rule out of a symmetric deadlock, and the e-puck's controlled point.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "morepucks/control/half_plane_qp.hpp"
#include "morepucks/control/safety_filter.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

#include "support/test_support.hpp"

namespace morepucks::control {
namespace {

bool meets(Vec2 u, const std::vector<HalfPlane>& hs, double radius, double slack) {
  if (std::sqrt(dot(u, u)) > radius + slack) return false;
  for (const auto& h : hs) {
    if (dot(h.a, u) < h.b - slack * std::sqrt(dot(h.a, h.a))) return false;
  }
  return true;
}

TEST(HalfPlaneQp, MatchesABruteForceSearchOfTheFeasibleSet) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ud(-1.0, 1.0);
  int compared = 0;
  for (int instance = 0; instance < 300; ++instance) {
    const double radius = 0.2 + 0.8 * std::abs(ud(rng));
    const Vec2 nominal{ud(rng), ud(rng)};
    std::vector<HalfPlane> hs(1 + instance % 6);
    for (auto& h : hs) h = {{ud(rng), ud(rng)}, 0.4 * ud(rng)};
    const HalfPlaneQpResult r = closestFeasible(nominal, hs, radius);
    // the oracle: every point of a 0.004-spaced grid over the disc
    const double step = 0.004;
    double best = std::numeric_limits<double>::infinity();
    for (double x = -radius; x <= radius; x += step) {
      for (double y = -radius; y <= radius; y += step) {
        if (meets({x, y}, hs, radius, 0.0)) {
          best = std::min(best, std::sqrt(dot(Vec2{x, y} - nominal, Vec2{x, y} - nominal)));
        }
      }
    }
    if (!std::isfinite(best)) {
      continue;  // an empty or too thin set for the grid
    }
    ++compared;
    ASSERT_TRUE(r.feasible) << "instance " << instance;
    EXPECT_TRUE(meets(r.u, hs, radius, 1e-9)) << "instance " << instance;
    const double d = std::sqrt(dot(r.u - nominal, r.u - nominal));
    EXPECT_LE(d, best + 1e-12) << "no feasible grid point is closer, instance " << instance;
  }
  EXPECT_GT(compared, 150);
}

TEST(HalfPlaneQp, AnInfeasibleSetGivesTheLeastViolatingCommand) {
  // u_x >= 0.3 and u_x <= -0.1: 0.2 apart; moved back by 0.2 each they meet at u_x = 0.1.
  const HalfPlaneQpResult r = closestFeasible({0.5, 0.2}, {{{1.0, 0.0}, 0.3}, {{-2.0, 0.0}, 0.2}}, 1.0);
  EXPECT_FALSE(r.feasible);
  EXPECT_NEAR(r.violation, 0.2, 1e-9);
  EXPECT_NEAR(r.u.x, 0.1, 1e-6);
  EXPECT_NEAR(r.u.y, 0.2, 1e-6) << "and otherwise as close to the nominal as it can";
  EXPECT_TRUE(std::isfinite(r.u.x) && std::isfinite(r.u.y));
}

ControlInput twoRobots(Vec2 self, Vec2 other, const Arena* arena) {
  ControlInput in;
  in.self = RobotId{1};
  in.pose = {self.x, self.y, 0.0};
  in.arena = arena;
  in.neighbours.push_back({RobotId{2}, {other.x, other.y, 0.0}, {}, 0.0, distance(self, other)});
  return in;
}

ModelConfig singleIntegrator() {
  ModelConfig m;
  m.kind = ModelKind::single_integrator;
  m.max_speed_m_s = 0.2;
  return m;
}

SafetyFilterConfig on() {
  SafetyFilterConfig c;
  c.enabled = true;
  return c;
}

TEST(SafetyFilter, LeavesACommandThatIsAlreadySafeUntouched) {
  const Arena arena;
  const SafetyFilter filter(on(), singleIntegrator());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ud(-0.1, 0.1);
  for (int k = 0; k < 200; ++k) {
    // a neighbour 0.6 m away and the walls 0.5 m away: no barrier is near its limit
    const Command nominal = Command::velocity({ud(rng), ud(rng)});
    const FilterOutcome f = filter.apply(nominal, twoRobots({1.0, 0.75}, {1.6, 0.75}, &arena));
    EXPECT_FALSE(f.active);
    EXPECT_EQ(f.command.planar.x, nominal.planar.x);
    EXPECT_EQ(f.command.planar.y, nominal.planar.y);
    EXPECT_EQ(f.deviation_m_s, 0.0);
  }
}

SafetyFilterConfig barrierOnly() {
  SafetyFilterConfig c = on();
  c.deadlock_resolution = false;  // the least-squares projection alone
  return c;
}

TEST(SafetyFilter, KeepsItsShareOfThePairwiseBarrier) {
  const SafetyFilterConfig c = barrierOnly();
  const SafetyFilter filter(c, singleIntegrator());
  const Vec2 p{1.0, 0.75};
  const Vec2 q{1.13, 0.75};  // 3 cm beyond D_s = 0.10 m
  const FilterOutcome f = filter.apply(Command::velocity({0.1, 0.02}), twoRobots(p, q, nullptr));
  ASSERT_TRUE(f.active);
  const Vec2 d = p - q;
  const double h = dot(d, d) - c.safety_distance_m * c.safety_distance_m;
  EXPECT_NEAR(2.0 * dot(d, f.command.planar), -0.5 * c.gain * h * h * h, 1e-12) << "on the constraint: the closest";
  EXPECT_NEAR(f.command.planar.y, 0.02, 1e-12) << "what does not approach the neighbour is kept";
  EXPECT_NEAR(f.deviation_m_s, 0.1 - f.command.planar.x, 1e-12);
}

TEST(SafetyFilter, BreaksAHeadOnDeadlockToTheRight) {
  SafetyFilterConfig c = on();
  const Arena arena;
  // at the barrier's edge, sent straight at each other: the filter would hold it still
  const ControlInput in = twoRobots({1.0, 0.75}, {1.1, 0.75}, &arena);
  c.deadlock_resolution = false;
  const FilterOutcome held = SafetyFilter(c, singleIntegrator()).apply(Command::velocity({0.1, 0.0}), in);
  EXPECT_LT(std::sqrt(dot(held.command.planar, held.command.planar)), 1e-6);
  EXPECT_FALSE(held.deadlock);
  c.deadlock_resolution = true;
  const FilterOutcome moved = SafetyFilter(c, singleIntegrator()).apply(Command::velocity({0.1, 0.0}), in);
  EXPECT_TRUE(moved.deadlock);
  EXPECT_LT(moved.command.planar.y, -0.05) << "it steps aside to its right (-y when heading +x)";
  EXPECT_LE(moved.command.planar.x, 1e-9) << "without approaching the neighbour";
}

TEST(SafetyFilter, AnEpuckIsFilteredAtItsControlledPoint) {
  ModelConfig epuck;  // e-puck, look-ahead 0.03 m
  const SafetyFilterConfig c = barrierOnly();
  const SafetyFilter filter(c, epuck);
  // robots 0.18 m apart on x: their controlled points (0.03 ahead, heading +x) 0.18 m apart, and
  // D_s + 2 l = 0.16 m
  ControlInput in = twoRobots({1.0, 0.75}, {1.18, 0.75}, nullptr);
  in.lookahead_m = epuck.controlledPointOffset_m();
  const FilterOutcome unicycle = filter.apply(Command::unicycle(0.1, 0.0), in);
  ASSERT_TRUE(unicycle.active);
  EXPECT_EQ(unicycle.command.kind, CommandKind::velocity) << "the filtered point velocity, linearised by the adapter";
  const Vec2 d = in.controlledPoint() - in.controlledPoint(in.neighbours[0].pose);
  const double h = dot(d, d) - 0.16 * 0.16;
  EXPECT_NEAR(2.0 * dot(d, unicycle.command.planar), -0.5 * c.gain * h * h * h, 1e-12);
  // wheel speeds are the same point velocity: 100 steps/s on both wheels is v = 100 * pi * 0.041 / 1000
  const FilterOutcome wheels = filter.apply(Command::wheels(100.0, 100.0), in);
  ASSERT_TRUE(wheels.active);
  EXPECT_NEAR(wheels.command.planar.x, unicycle.command.planar.x, 1e-12);
  EXPECT_NEAR(wheels.deviation_m_s, 100.0 * std::acos(-1.0) * 0.041 / 1000.0 - wheels.command.planar.x, 1e-12);
  // a turn in place far from everything passes as it is
  ControlInput alone = in;
  alone.neighbours.clear();
  const FilterOutcome turn = filter.apply(Command::unicycle(0.0, 1.0), alone);
  EXPECT_FALSE(turn.active);
  EXPECT_EQ(turn.command.kind, CommandKind::unicycle);
}

TEST(SafetyFilter, NeverLooksBeyondTheSensingRangeAndKeepsOffTheWalls) {
  const SafetyFilterConfig c = barrierOnly();
  const Arena arena;
  const SafetyFilter filter(c, singleIntegrator());
  ControlInput in = twoRobots({1.0, 0.75}, {1.11, 0.75}, &arena);
  in.sensing_range_m = 0.1;  // the neighbour 0.11 m away is not perceived
  EXPECT_FALSE(filter.apply(Command::velocity({0.1, 0.0}), in).active);
  in.neighbours.clear();
  in.pose = {0.06, 0.75, 0.0};  // 1 cm beyond the wall clearance D_s / 2
  const FilterOutcome f = filter.apply(Command::velocity({-0.1, 0.0}), in);
  ASSERT_TRUE(f.active);
  const double h = 0.06 * 0.06 - 0.05 * 0.05;
  EXPECT_NEAR(2.0 * 0.06 * f.command.planar.x, -c.gain * h * h * h, 1e-12);
}

TEST(SafetyFilter, ABarrierWhoseGradientVanishesStillPushesOut) {
  const SafetyFilterConfig c = barrierOnly();
  const Arena arena;
  const SafetyFilter filter(c, singleIntegrator());
  // on the wall itself (d = 0): the worst h, and the filter still forbids going further out
  ControlInput wall = twoRobots({0.0, 0.75}, {1.5, 0.75}, &arena);
  const FilterOutcome w = filter.apply(Command::velocity({-0.1, 0.0}), wall);
  ASSERT_TRUE(w.active);
  EXPECT_GT(w.command.planar.x, 0.0) << "pushed back into the arena";
  // two robots measured at the same point: they part, in opposite directions
  const ControlInput one = twoRobots({1.0, 0.75}, {1.0, 0.75}, &arena);
  ControlInput two = one;
  two.self = RobotId{2};
  two.neighbours[0].id = RobotId{1};
  const FilterOutcome a = filter.apply(Command::velocity({0.0, 0.0}), one);
  const FilterOutcome b = filter.apply(Command::velocity({0.0, 0.0}), two);
  ASSERT_TRUE(a.active && b.active);
  EXPECT_LT(a.command.planar.x, 0.0);
  EXPECT_GT(b.command.planar.x, 0.0);
  for (const FilterOutcome& f : {w, a, b}) {
    EXPECT_TRUE(std::isfinite(f.command.planar.x) && std::isfinite(f.command.planar.y));
  }
}

TEST(SafetyFilter, ConfigurationReadsAndWritesBack) {
  const JsonDocument doc = JsonDocument::parse(
      R"({"enabled": true, "safety_distance_m": 0.12, "gain": 500, "walls": false, "deadlock_resolution": false})",
      "f.json");
  const SafetyFilterConfig c = safetyFilterConfigFromJson(doc.root(), {});
  EXPECT_TRUE(c.enabled);
  EXPECT_EQ(c.safety_distance_m, 0.12);
  EXPECT_EQ(c.gain, 500.0);
  EXPECT_FALSE(c.walls);
  EXPECT_TRUE(c.obstacles);
  EXPECT_EQ(toJson(safetyFilterConfigFromJson(JsonDocument::parse(toJson(c).dump(), "b").root(), {})), toJson(c));
  MOREPUCKS_EXPECT_THROW_WITH(
      safetyFilterConfigFromJson(JsonDocument::parse(R"({"safety_radius_m": 0.1})", "f.json").root(), {}), ConfigError,
      "f.json: /safety_radius_m: unknown field");
  EXPECT_TRUE(filterSupports(ModelKind::epuck));
  EXPECT_FALSE(filterSupports(ModelKind::double_integrator));
}

}  // namespace
}  // namespace morepucks::control
