// SPDX-License-Identifier: GPL-3.0-or-later
// The weighted-graph formation family (thesis §3.4): edge tension and weights, virtual relabeling,
// hop-count broadcasting, obstacle perception, and closed loops through the simulator (never below
// δ, the square forms and moves, obstacles, the energy never rises, relabeling escapes the swap).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "support/test_support.hpp"
#include "weighted/broadcast.hpp"
#include "weighted/edge_tension.hpp"
#include "weighted/obstacle_points.hpp"
#include "weighted/relabeling.hpp"

namespace morepucks {
namespace {

using controllers::EdgeTension;

// Eq. 3.81 written out here, independent of edgeEnergy: alpha (coth(z) + l/K) minus its minimum,
// found by a fine scan.
double tensionByHand(double alpha, double delta, double k, double l) {
  return alpha * (1.0 / std::tanh((l - delta) / k) + l / k);
}

TEST(EdgeTension, ConstantPutsTheMinimumAtTheDesiredDistance) {
  for (const auto& [desired, delta] : {std::pair{0.4, 0.15}, std::pair{0.566, 0.15}, std::pair{0.25, 0.0}}) {
    const double k = controllers::tensionConstant(desired, delta);
    double best_l = 0.0, best_v = 1e300;
    for (double l = delta + 1e-4; l < 3.0 * desired; l += 1e-5) {
      const double v = tensionByHand(1.0, delta, k, l);
      if (v < best_v) {
        best_v = v;
        best_l = l;
      }
    }
    EXPECT_NEAR(best_l, desired, 2e-5);
    const EdgeTension e{1.0, delta, k};
    EXPECT_NEAR(controllers::edgeEnergy(e, desired), 0.0, 1e-12) << "V_min makes the minimum zero (Eq. 3.82)";
    EXPECT_NEAR(controllers::edgeEnergy(e, best_l), 0.0, 1e-9);
    EXPECT_NEAR(controllers::desiredDistance(e), desired, 1e-12);
  }
  EXPECT_THROW(controllers::tensionConstant(0.1, 0.15), InvalidArgument);
}

TEST(EdgeTension, WeightIsKTimesTheSlopeOfTheEnergy) {
  // Eq. 3.84: dV/dl = w / K. Central differences of the hand-written energy.
  const double alpha = 2.5, delta = 0.15, k = controllers::tensionConstant(0.4, delta);
  const EdgeTension e{alpha, delta, k};
  for (double l : {0.16, 0.2, 0.3, 0.4, 0.5, 0.9}) {
    const double h = 1e-6;
    const double slope = (tensionByHand(alpha, delta, k, l + h) - tensionByHand(alpha, delta, k, l - h)) / (2 * h);
    EXPECT_NEAR(controllers::edgeWeight(e, l), k * slope, 1e-5 * std::max(1.0, std::abs(k * slope))) << l;
  }
  EXPECT_LT(controllers::edgeWeight(e, 0.3), 0.0) << "repulsive below D";
  EXPECT_GT(controllers::edgeWeight(e, 0.5), 0.0) << "attractive above D";
  EXPECT_LT(controllers::edgeWeight(e, delta + 1e-4), -1e5) << "unbounded repulsion at delta";
  EXPECT_NEAR(controllers::edgeWeight(e, 10.0), alpha, 1e-9) << "tends to alpha far away";
}

std::vector<Vec2> square(double side, Vec2 c, double turn) {
  std::vector<Vec2> out;
  for (const Vec2 v : {Vec2{-0.5, -0.5}, Vec2{0.5, -0.5}, Vec2{0.5, 0.5}, Vec2{-0.5, 0.5}}) {
    const double x = side * v.x, y = side * v.y;
    out.push_back(c + Vec2{x * std::cos(turn) - y * std::sin(turn), x * std::sin(turn) + y * std::cos(turn)});
  }
  return out;
}

TEST(Relabeling, ResidualIsZeroForARotatedMirroredCopyOnly) {
  const auto places = square(0.4, {0, 0}, 0.0);
  const auto robots = square(0.4, {1.0, 0.7}, 0.3);
  EXPECT_NEAR(controllers::placementResidual(robots, places, {0, 1, 2, 3}), 0.0, 1e-12);
  EXPECT_NEAR(controllers::placementResidual(robots, places, {1, 2, 3, 0}), 0.0, 1e-12);
  EXPECT_NEAR(controllers::placementResidual(robots, places, {3, 2, 1, 0}), 0.0, 1e-12) << "mirror image";
  // Swapping two neighbours: brute force over rotations and reflections gives the residual.
  const std::vector<std::size_t> swapped{0, 1, 3, 2};
  double brute = 1e300;
  for (int mirror = 0; mirror < 2; ++mirror) {
    for (double a = 0.0; a < kTwoPi; a += 1e-4) {
      double r = 0.0;
      for (std::size_t k = 0; k < 4; ++k) {
        Vec2 q = places[swapped[k]];
        if (mirror) q.x = -q.x;
        const Vec2 rot{q.x * std::cos(a) - q.y * std::sin(a), q.x * std::sin(a) + q.y * std::cos(a)};
        const Vec2 d = (robots[k] - Vec2{1.0, 0.7}) - rot;
        r += d.x * d.x + d.y * d.y;
      }
      brute = std::min(brute, r);
    }
  }
  EXPECT_NEAR(controllers::placementResidual(robots, places, swapped), brute, 1e-6);
  EXPECT_GT(brute, 0.01);
}

TEST(Relabeling, FindsAFittingAssignmentFromAnyPermutation) {
  std::mt19937_64 rng(7);
  const std::vector<Vec2> places{{0.0, 0.3}, {0.25, 0.1}, {0.15, -0.2}, {-0.15, -0.2}, {-0.25, 0.1}, {0.0, 0.0}};
  std::vector<std::size_t> truth(places.size());
  for (int trial = 0; trial < 50; ++trial) {
    std::iota(truth.begin(), truth.end(), 0);
    std::shuffle(truth.begin(), truth.end(), rng);
    std::uniform_real_distribution<double> u(-kPi, kPi);
    const double a = u(rng);
    std::vector<Vec2> robots;
    for (std::size_t k = 0; k < places.size(); ++k) {  // robot k stands on place truth[k], turned by a
      const Vec2 q = places[truth[k]];
      robots.push_back(Vec2{1, 1} + Vec2{q.x * std::cos(a) - q.y * std::sin(a), q.x * std::sin(a) + q.y * std::cos(a)});
    }
    std::vector<std::size_t> identity(places.size());
    std::iota(identity.begin(), identity.end(), 0);
    const auto chosen = controllers::relabel(robots, places, identity, 1e-4);
    EXPECT_NEAR(controllers::placementResidual(robots, places, chosen), 0.0, 1e-9) << trial;
    std::vector<std::size_t> sorted = chosen;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, identity) << "a permutation";
    EXPECT_EQ(controllers::relabel(robots, places, chosen, 1e-4), chosen) << "a fitting assignment is kept";
  }
}

TEST(Relabeling, TiesOnASymmetricShapeKeepTheCurrentPlaces) {
  // Every cyclic shift fits a square equally well: the current places are kept (no needless swaps).
  const auto places = square(0.4, {0, 0}, 0.0);
  const auto robots = square(0.4, {1, 1}, 0.5 * kPi + 0.01);
  const std::vector<std::size_t> current{2, 3, 0, 1};
  EXPECT_EQ(controllers::relabel(robots, places, current, 0.0), current);
}

// Hop-count broadcasting on a chain 1 - 2 - ... - N, run in synchronous rounds: in a round every
// robot measures its chain neighbours, merges what they sent in the previous round, and sends.
struct Chain {
  explicit Chain(std::size_t n) : tables(n) {
    for (std::size_t k = 0; k < n; ++k) {
      positions.push_back({0.1 + 0.15 * static_cast<double>(k), 0.5 + 0.05 * std::sin(static_cast<double>(k))});
      tables[k].reset(RobotId{static_cast<int>(k + 1)}, 100.0);
    }
  }
  void round(double t) {
    std::vector<std::vector<control::OutgoingMessage>> sent(tables.size());
    for (std::size_t k = 0; k < tables.size(); ++k) {
      std::vector<std::pair<RobotId, Vec2>> seen;
      for (std::size_t j : {k - 1, k + 1}) {
        if (j < tables.size()) seen.emplace_back(RobotId{static_cast<int>(j + 1)}, positions[j] - positions[k]);
      }
      tables[k].observe(t, seen);
      for (std::size_t j : {k - 1, k + 1}) {
        if (j >= tables.size()) continue;
        for (const auto& m : last[j]) {
          tables[k].receive(t, {RobotId{static_cast<int>(j + 1)}, std::nullopt, m.topic, m.data, t});
        }
      }
      sent[k] = tables[k].packets();
    }
    last = sent;
  }
  std::vector<Vec2> positions;
  std::vector<controllers::BroadcastTable> tables;
  std::vector<std::vector<control::OutgoingMessage>> last = std::vector<std::vector<control::OutgoingMessage>>(64);
};

TEST(Broadcast, EveryRobotOnAChainLearnsEveryTeammateInNMinus1Rounds) {
  // Hop distance h is learnt in round h (round 1 measures the neighbours, each later round adds one
  // hop): all N - 1 teammates after N - 1 rounds, with the chain distance as hop count, and no sooner.
  const std::size_t n = 7;
  Chain chain(n);
  for (std::size_t r = 1; r <= n - 1; ++r) {
    chain.round(static_cast<double>(r));
    for (std::size_t k = 0; k < n; ++k) {
      const auto& known = chain.tables[k].known();
      for (std::size_t j = 0; j < n; ++j) {
        if (j == k) continue;
        const std::size_t hops = j > k ? j - k : k - j;
        const auto it = known.find(RobotId{static_cast<int>(j + 1)});
        ASSERT_EQ(it != known.end(), hops <= r) << "robot " << k + 1 << " about " << j + 1 << " in round " << r;
        if (it == known.end()) continue;
        EXPECT_EQ(it->second.hops, static_cast<int>(hops));
        EXPECT_NEAR(distance(it->second.relative_m, chain.positions[j] - chain.positions[k]), 0.0, 1e-12);
      }
    }
  }
  for (const auto& t : chain.tables) {
    EXPECT_EQ(t.known().size(), n - 1);
  }
}

TEST(Broadcast, LongTablesAreSplitAndKeepTheLowestHopCount) {
  controllers::BroadcastTable sender, receiver;
  sender.reset(RobotId{1}, 10.0);
  receiver.reset(RobotId{100}, 10.0);
  std::vector<std::pair<RobotId, Vec2>> seen;
  for (int id = 2; id <= 40; ++id) seen.emplace_back(RobotId{id}, Vec2{0.01 * id, -0.02 * id});
  sender.observe(0.0, seen);
  const auto packets = sender.packets();
  ASSERT_EQ(packets.size(), 3U) << "39 entries, 15 per message";
  std::size_t entries = 0;
  for (const auto& p : packets) {
    EXPECT_LE(p.data.size(), control::kMaxMessageValues);
    EXPECT_EQ(p.data.size(), 4 * static_cast<std::size_t>(p.data[1]) + 2) << "the 4|N_j| + 2 vector";
    entries += static_cast<std::size_t>(p.data[1]);
  }
  EXPECT_EQ(entries, 39U);
  // The receiver sees the sender at (1, 1) and robot 5 directly: 5 stays at hop 1, the rest at hop 2.
  receiver.observe(0.0, {{RobotId{1}, Vec2{1.0, 1.0}}, {RobotId{5}, Vec2{9.0, 9.0}}});
  for (const auto& p : packets) receiver.receive(0.0, {RobotId{1}, std::nullopt, p.topic, p.data, 0.0});
  EXPECT_EQ(receiver.known().size(), 40U);
  EXPECT_EQ(receiver.known().at(RobotId{5}).hops, 1);
  EXPECT_NEAR(receiver.known().at(RobotId{5}).relative_m.x, 9.0, 1e-12);
  EXPECT_EQ(receiver.known().at(RobotId{7}).hops, 2);
  EXPECT_NEAR(receiver.known().at(RobotId{7}).relative_m.x, 1.07, 1e-12);
  EXPECT_NEAR(receiver.known().at(RobotId{7}).relative_m.y, 1.0 - 0.14, 1e-12);
}

TEST(Broadcast, MalformedPacketsAreDroppedAndCounted) {
  controllers::BroadcastTable t;
  t.reset(RobotId{1}, 1.0);
  t.observe(0.0, {{RobotId{2}, Vec2{0.3, 0.0}}});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::vector<double>> bad{{},                         // no header
                                             {3, 1, 5, 0.1, 0.2, 1},     // claims another sender
                                             {2, -1},                    // negative count (was cast to size_t)
                                             {2, -1, 5, 0.1, 0.2, 1},    //   ... with an entry
                                             {2, 0.5, 5, 0.1},           // count not an integer
                                             {2, nan},                   // count not a number
                                             {2, 2, 5, 0.1, 0.2, 1},     // count 2, one entry
                                             {2, 1, 5, 0.1, 0.2, 1, 7},  // trailing value
                                             {2, 1, 5, nan, 0.2, 1},     // non-finite position
                                             {2, 1, 5, 0.1, 0.2, 0},     // hop count 0
                                             {2, 1, 5.5, 0.1, 0.2, 1},   // id not an integer
                                             {2, 1, -5, 0.1, 0.2, 1}};   // negative id
  for (const auto& d : bad) {
    EXPECT_NO_THROW(t.receive(0.0, {RobotId{2}, std::nullopt, controllers::kBroadcastTopic, d, 0.0}));
  }
  EXPECT_EQ(t.dropped(), bad.size());
  EXPECT_EQ(t.known().size(), 1U) << "nothing learned from a malformed packet";
  t.receive(0.0, {RobotId{2}, std::nullopt, controllers::kBroadcastTopic, {2, 1, 5, 0.1, 0.2, 1}, 0.0});
  EXPECT_EQ(t.dropped(), bad.size()) << "a good packet is not counted";
  ASSERT_TRUE(t.relative(RobotId{5}));
  EXPECT_NEAR(t.relative(RobotId{5})->x, 0.4, 1e-12);
  EXPECT_NEAR(t.relative(RobotId{5})->y, 0.2, 1e-12);
  t.reset(RobotId{1}, 1.0);
  EXPECT_EQ(t.dropped(), 0U);
}

TEST(Broadcast, AnEqualHopCountRefreshesOnlyThroughTheSameRelay) {
  // Robot 1 sees relays 2 and 3; both report robot 9 one hop away. The copy via 2 is not refreshed by
  // 3 at the same hop count, so when 2 stops reporting it expires after max_age (0.5 s).
  controllers::BroadcastTable t;
  t.reset(RobotId{1}, 0.5);
  const std::vector<std::pair<RobotId, Vec2>> relays{{RobotId{2}, Vec2{0.3, 0.0}}, {RobotId{3}, Vec2{0.0, 0.3}}};
  auto from = [](int sender, double t_s) {
    return control::Message{RobotId{sender},
                            std::nullopt,
                            controllers::kBroadcastTopic,
                            {static_cast<double>(sender), 1, 9, 0.1, 0.0, 1},
                            t_s};
  };
  t.observe(0.0, relays);
  t.receive(0.0, from(2, 0.0));
  ASSERT_TRUE(t.relative(RobotId{9}));
  EXPECT_NEAR(t.relative(RobotId{9})->x, 0.4, 1e-12) << "via 2";
  t.observe(0.4, relays);
  t.receive(0.4, from(3, 0.4));
  EXPECT_NEAR(t.relative(RobotId{9})->x, 0.4, 1e-12) << "3 does not refresh 2's copy";
  EXPECT_NEAR(t.known().at(RobotId{9}).t_s, 0.0, 1e-12);
  t.observe(0.6, relays);
  EXPECT_FALSE(t.relative(RobotId{9})) << "2's copy expired";
  t.receive(0.6, from(3, 0.6));
  ASSERT_TRUE(t.relative(RobotId{9}));
  EXPECT_NEAR(t.relative(RobotId{9})->y, 0.3, 1e-12) << "now via 3";
  t.receive(0.9, from(3, 0.9));  // the same relay refreshes
  t.observe(1.3, relays);
  ASSERT_TRUE(t.relative(RobotId{9})) << "refreshed at 0.9 s by its own relay";
  EXPECT_EQ(t.known().at(RobotId{9}).hops, 2);
}

TEST(Broadcast, TeammatesBeyondOneStepsPacketsAreCountedAsUnsent) {
  const std::size_t capacity = control::kMaxMessagesPerStep * controllers::kBroadcastEntriesPerMessage;
  for (const std::size_t n : {capacity, capacity + 7}) {
    controllers::BroadcastTable t;
    t.reset(RobotId{1}, 1.0);
    std::vector<std::pair<RobotId, Vec2>> seen;
    for (std::size_t k = 0; k < n; ++k) seen.emplace_back(RobotId{static_cast<int>(k + 2)}, Vec2{0.001 * k, 0.0});
    t.observe(0.0, seen);
    std::size_t sent = 0;
    for (const auto& p : t.packets()) sent += static_cast<std::size_t>(p.data[1]);
    EXPECT_EQ(sent, std::min(n, capacity));
    EXPECT_EQ(t.unsent(), n - sent) << n;
  }
}

TEST(ObstaclePerception, ClosestSurfacePointsWithinTheSensingDistance) {
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.0, 0.5}, 0.1});
  arena.obstacles.push_back(PolygonObstacle{Polygon{{{1.5, 1.0}, {1.7, 1.0}, {1.7, 1.2}, {1.5, 1.2}}}});
  const auto near_circle = controllers::perceiveObstacles(arena, {1.0 + 0.06, 0.5 + 0.08}, 0.15);
  ASSERT_EQ(near_circle.size(), 1U);
  EXPECT_NEAR(near_circle[0].distance_m, 0.0, 1e-12);  // |(0.06, 0.08)| = 0.1: on the surface
  const auto a = controllers::perceiveObstacles(arena, {1.0 + 0.12, 0.5 + 0.16}, 0.15);
  ASSERT_EQ(a.size(), 1U);
  EXPECT_NEAR(a[0].distance_m, 0.1, 1e-12);
  EXPECT_NEAR(distance(a[0].position_m, {1.06, 0.58}), 0.0, 1e-12);
  const auto b = controllers::perceiveObstacles(arena, {1.6, 0.9}, 0.15);
  ASSERT_EQ(b.size(), 1U);
  EXPECT_NEAR(distance(b[0].position_m, {1.6, 1.0}), 0.0, 1e-12);
  EXPECT_TRUE(controllers::perceiveObstacles(arena, {0.3, 0.3}, 0.15).empty()) << "unknown until within range";
}

// ---- Closed loops through the simulator -------------------------------------------------------

std::vector<Vec2> controlledPoints(const sim::Simulator& sim, double lookahead_m) {
  std::vector<Vec2> out;
  for (const auto& r : sim.robots()) {
    const Pose2D p = r.body.pose();
    out.push_back(p.position() + headingVector(p.theta_rad) * lookahead_m);
  }
  return out;
}

double smallestPairDistance(const std::vector<Vec2>& pts) {
  double d = 1e300;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (std::size_t j = i + 1; j < pts.size(); ++j) d = std::min(d, distance(pts[i], pts[j]));
  }
  return d;
}

// Largest |distance - side or diagonal| over the six pairs of a square of the given side, whatever
// robot stands where (the sorted distances: four sides, two diagonals).
double squareError(const std::vector<Vec2>& pts, double side) {
  std::vector<double> d;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (std::size_t j = i + 1; j < pts.size(); ++j) d.push_back(distance(pts[i], pts[j]));
  }
  std::sort(d.begin(), d.end());
  double worst = 0.0;
  for (std::size_t k = 0; k < d.size(); ++k) {
    worst = std::max(worst, std::abs(d[k] - (k < 4 ? side : side * std::sqrt(2.0))));
  }
  return worst;
}

double diagnostic(const sim::SimRobot& r, const std::string& name) {
  for (const auto& d : r.diagnostics) {
    if (d.name == name) return d.value;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(WeightedGraphFormation, ShippedSquareFormsNeverBelowDeltaAndMoves) {
  for (std::uint64_t seed : {1u, 2u}) {
    const auto s = sim::loadScenario(test::sourcePath("config/scenarios/thesis/weighted-square.json"), seed);
    sim::Simulator sim(s);
    double closest = 1e300;
    double before = -1.0;
    Vec2 c20;
    while (!sim.finished()) {
      sim.step();
      const auto pts = controlledPoints(sim, 0.03);
      closest = std::min(closest, smallestPairDistance(pts));
      if (before < 0.0 && sim.time_s() >= 20.0 - 1e-9) {
        before = squareError(pts, 0.4);
        c20 = centroid(pts);
      }
    }
    const auto pts = controlledPoints(sim, 0.03);
    EXPECT_GT(closest, 0.15) << "Prop. 3.8, seed " << seed;
    EXPECT_LT(before, 0.01) << "formed before the drift, seed " << seed;
    EXPECT_LT(squareError(pts, 0.4), 0.01) << "formed at the end, seed " << seed;
    EXPECT_NEAR(centroid(pts).x - c20.x, 0.02 * 30.0, 0.03) << "moved 0.6 m along +x, seed " << seed;
    EXPECT_NEAR(centroid(pts).y - c20.y, 0.0, 0.03);
    // Every robot sees all three teammates and holds the same labels (Table 3.1 computed alike).
    std::vector<double> hashes;
    for (const auto& r : sim.robots()) {
      EXPECT_EQ(diagnostic(r, "known_teammates"), 3.0) << "seed " << seed;
      EXPECT_EQ(diagnostic(r, "broadcast_dropped"), 0.0);
      hashes.push_back(diagnostic(r, "label_hash"));
    }
    EXPECT_GT(hashes[0], 0.0);
    for (const double h : hashes) EXPECT_EQ(h, hashes[0]) << "the same assignment on every robot, seed " << seed;
  }
}

TEST(WeightedGraphFormation, ObstaclesNeverCloserThanDeltaO) {
  const auto s = sim::loadScenario(test::sourcePath("config/scenarios/thesis/weighted-obstacles.json"), 1);
  sim::Simulator sim(s);
  double clearance = 1e300;
  double x_start = 0.0;
  while (!sim.finished()) {
    sim.step();
    for (const Vec2 p : controlledPoints(sim, 0.03)) clearance = std::min(clearance, s.arena.distanceToObstacles(p));
    if (std::abs(sim.time_s() - 10.0) < 0.5e-3) x_start = centroid(controlledPoints(sim, 0.03)).x;
  }
  EXPECT_GT(clearance, 0.10) << "Prop. 3.9";
  EXPECT_GT(centroid(controlledPoints(sim, 0.03)).x - x_start, 0.9)
      << "the ring went past the obstacles, most of its 1.2 m drift, without stalling";
}

// Single integrators driven directly (no simulator): Euler steps of 1 ms with the whole group seen.
struct DirectRun {
  DirectRun(const std::string& params, std::vector<Vec2> start) : x(std::move(start)) {
    const auto& reg = control::ControllerRegistry::instance();
    const auto& info = *reg.find("weighted_graph_formation");
    const JsonDocument doc = JsonDocument::parse(params, "t");
    for (std::size_t k = 0; k < x.size(); ++k) group.push_back(RobotId{static_cast<int>(k + 1)});
    for (std::size_t k = 0; k < x.size(); ++k) {
      f.push_back(reg.create("weighted_graph_formation", control::ParamSet::fromJson(info.params, doc.root(), "t")));
      control::ResetContext ctx;
      ctx.self = group[k];
      ctx.group = group;
      f.back()->reset(ctx);
    }
  }
  // One step; returns the energy the first robot reports (every robot sees every pair).
  double step(double dt) {
    std::vector<Vec2> u(x.size());
    double energy = 0.0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      control::ControlInput in;
      in.self = group[k];
      in.t_s = t;
      in.dt_s = dt;
      in.pose = {x[k].x, x[k].y, 0.0};
      in.group_size = x.size();
      for (std::size_t j = 0; j < x.size(); ++j) {
        if (j != k) in.neighbours.push_back({group[j], {x[j].x, x[j].y, 0.0}, {}, 0.0, distance(x[j], x[k])});
      }
      const auto out = f[k]->step(in);
      u[k] = out.command.planar;
      last[k].clear();
      for (const auto& d : out.diagnostics) last[k][d.name] = d.value;
      if (k == 0) {
        for (const auto& d : out.diagnostics) {
          if (d.name == "tension_energy") energy = d.value;
        }
      }
    }
    for (std::size_t k = 0; k < x.size(); ++k) x[k] += u[k] * dt;
    t += dt;
    return energy;
  }
  std::vector<Vec2> x;
  std::vector<RobotId> group;
  std::vector<std::unique_ptr<control::ControlFunction>> f;
  std::vector<std::map<std::string, double>> last = std::vector<std::map<std::string, double>>(x.size());
  double t = 0.0;
};

// Eq. 3.85 written out: the sum over pairs of Eq. 3.81 for a square of side 0.4 with its places in
// id order (0-1-2-3 around), delta 0.15, alpha 1.
double squareEnergyByHand(const std::vector<Vec2>& x, const std::vector<std::size_t>& place) {
  const std::vector<Vec2> p{{-0.2, -0.2}, {0.2, -0.2}, {0.2, 0.2}, {-0.2, 0.2}};
  double v = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = i + 1; j < 4; ++j) {
      const double d = distance(p[place[i]], p[place[j]]);
      const double k = (d - 0.15) / std::asinh(1.0);
      const double vmin = std::sqrt(2.0) + 0.15 / k + std::asinh(1.0);
      const double l = distance(x[i], x[j]);
      v += 1.0 / std::tanh((l - 0.15) / k) + l / k - vmin;
    }
  }
  return v;
}

constexpr const char* kSquare =
    R"({"gain_1_s": 0.2, "delta_m": 0.15, "max_speed_m_s": 1.0, "shape": "custom",
        "offsets_m": [-0.2, -0.2, 0.2, -0.2, 0.2, 0.2, -0.2, 0.2], "broadcast": false, "relabeling": false})";

TEST(WeightedGraphFormation, TensionEnergyNeverRisesWithoutDrift) {
  // Prop. 3.7 on single integrators, Euler steps of 1 ms: V(t) is non-increasing, checked against
  // Eq. 3.85 evaluated here, and falls to (nearly) zero.
  DirectRun run(kSquare, {{0.3, 0.35}, {0.9, 0.3}, {0.8, 0.9}, {0.45, 0.6}});
  double previous = squareEnergyByHand(run.x, {0, 1, 2, 3});
  const double first = previous;
  for (int k = 0; k < 20000; ++k) {
    const double reported = run.step(0.001);
    const double v = squareEnergyByHand(run.x, {0, 1, 2, 3});
    ASSERT_LE(v, previous + 1e-12) << "step " << k;
    if (k % 1000 == 0) {
      EXPECT_NEAR(reported, squareEnergyByHand(run.x, {0, 1, 2, 3}), std::max(0.05 * reported, 1e-3)) << k;
    }
    previous = v;
  }
  EXPECT_GT(first, 1.0);
  EXPECT_LT(previous, 1e-6);
  EXPECT_LT(squareError(run.x, 0.4), 1e-3);
}

TEST(WeightedGraphFormation, RelabelingEscapesTheSwappedSquare) {
  // Fig. 3.24: robots 3 and 4 exchanged on a square (places 0, 1, 3, 2 around it). Without relabeling
  // the law settles in a local minimum of V that is not the square; with it, the square forms.
  const std::vector<Vec2> swapped{{0.8, 0.6}, {1.2, 0.6}, {0.8, 1.0}, {1.2, 1.0}};
  DirectRun stuck(kSquare, swapped);
  std::string relabel = kSquare;
  relabel.replace(relabel.find(R"("relabeling": false)"), 19, R"("relabeling": true)");
  DirectRun escapes(relabel, swapped);
  for (int k = 0; k < 30000; ++k) {
    stuck.step(0.001);
    escapes.step(0.001);
  }
  EXPECT_GT(squareError(stuck.x, 0.4), 0.03) << "deadlock without relabeling";
  EXPECT_GT(squareEnergyByHand(stuck.x, {0, 1, 2, 3}), 0.01);
  EXPECT_LT(squareError(escapes.x, 0.4), 1e-3) << "the square with relabeling";
}

TEST(WeightedGraphFormation, BroadcastingOnAChainGraphCompletesEveryView) {
  // Five single integrators 0.3 m apart on a line, sensing and communication range 0.35 m: a chain.
  // The line is the desired shape, so nobody moves much. A message sent at one control tick arrives
  // at the next: hop distance h is known from the h-th tick on (ticks counted from 1), so every robot
  // knows all 4 teammates at tick 4, and the two ends know only 3 at tick 3.
  const auto s = sim::parseScenario(
      R"({"duration_s": 2, "collisions": false, "channel": {"sensing_range_m": 0.35},
          "defaults": {"model": {"type": "single_integrator"}, "controller": {"name": "weighted_graph_formation",
            "params": {"shape": "line", "spacing_m": 0.3, "delta_m": 0.1}}},
          "robots": [{"id": 1, "pose": [0.4, 0.7, 0]}, {"id": 2, "pose": [0.7, 0.7, 0]}, {"id": 3, "pose": [1.0, 0.7, 0]},
                     {"id": 4, "pose": [1.3, 0.7, 0]}, {"id": 5, "pose": [1.6, 0.7, 0]}]})",
      "t");
  sim::Simulator sim(s);
  auto known = [&](std::size_t k) {
    for (const auto& d : sim.robots()[k].diagnostics) {
      if (d.name == "known_teammates") return d.value;
    }
    return -1.0;
  };
  std::vector<std::vector<double>> by_tick;
  while (by_tick.size() < 6) {
    const bool tick = sim.controlTickDue();
    sim.step();
    if (!tick) continue;
    by_tick.emplace_back();
    for (std::size_t k = 0; k < 5; ++k) by_tick.back().push_back(known(k));
  }
  EXPECT_EQ(by_tick[0], (std::vector<double>{1, 2, 2, 2, 1})) << "tick 1: the chain neighbours";
  EXPECT_EQ(by_tick[1], (std::vector<double>{2, 3, 4, 3, 2}));
  EXPECT_EQ(by_tick[2], (std::vector<double>{3, 4, 4, 4, 3}));
  for (std::size_t t = 3; t < by_tick.size(); ++t) EXPECT_EQ(by_tick[t], (std::vector<double>(5, 4.0))) << t;
  // The relayed view is the true shape: the robots stay on the line, 0.3 m apart.
  sim.runUntil(2.0);
  for (std::size_t k = 0; k + 1 < 5; ++k) {
    EXPECT_NEAR(distance(sim.robots()[k].body.pose().position(), sim.robots()[k + 1].body.pose().position()), 0.3,
                1e-3);
  }
}

TEST(WeightedGraphFormation, StifferEdgesKeepTheShapePastTheObstacles) {
  // Fig. 3.26: the same seed with alpha_ij = 1 and alpha_ij = 10; the mean of the worst pair error
  // while the formation moves (10-80 s) is several times smaller for the stiffer graph.
  // The 15 distances of a regular hexagon of radius 0.2 m, sorted: 6 sides, 6 short diagonals, 3
  // long ones; compared sorted with the true controlled points, whatever robot stands where.
  std::vector<double> want;
  for (int k = 0; k < 6; ++k) want.push_back(0.2);
  for (int k = 0; k < 6; ++k) want.push_back(0.2 * std::sqrt(3.0));
  for (int k = 0; k < 3; ++k) want.push_back(0.4);
  auto movingError = [&](const char* file) {
    const auto s = sim::loadScenario(test::sourcePath(std::string("config/scenarios/thesis/") + file), 3);
    sim::Simulator sim(s);
    double sum = 0.0;
    int n = 0;
    while (!sim.finished()) {
      const bool tick = sim.controlTickDue();
      sim.step();
      if (!tick || sim.time_s() < 10.0 || sim.time_s() >= 70.0) continue;  // while the drift moves it
      const auto x = controlledPoints(sim, 0.03);
      std::vector<double> d;
      for (std::size_t i = 0; i < x.size(); ++i) {
        for (std::size_t j = i + 1; j < x.size(); ++j) d.push_back(distance(x[i], x[j]));
      }
      std::sort(d.begin(), d.end());
      double worst = 0.0;
      for (std::size_t k = 0; k < d.size(); ++k) worst = std::max(worst, std::abs(d[k] - want[k]));
      sum += worst;
      ++n;
    }
    return sum / n;
  };
  const double flexible = movingError("weighted-obstacles.json");
  const double rigid = movingError("weighted-obstacles-rigid.json");
  EXPECT_GT(flexible, 3.0 * rigid) << flexible << " vs " << rigid;
  EXPECT_LT(rigid, 0.03);
}

// Worst |distance - 0.40 m| over the three pairs of true positions (single integrators) over the
// last 10 s (50-60 s): the issue's convergence measure for Fig. 3.27.
double settledTriangleError(const sim::Scenario& s) {
  sim::Simulator sim(s);
  double worst = 0.0;
  while (!sim.finished()) {
    sim.step();
    if (sim.time_s() < 50.0) continue;
    const auto x = controlledPoints(sim, 0.0);
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = i + 1; j < 3; ++j) worst = std::max(worst, std::abs(distance(x[i], x[j]) - 0.4));
    }
  }
  return worst;
}

sim::Scenario delayScenario(const std::string& file, std::uint64_t seed, bool delayed) {
  std::string text = test::readFile(test::sourcePath("config/scenarios/thesis/" + file));
  if (!delayed) {
    const std::string from = R"("delay_s": 0.5)";
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos);
    text.replace(at, from.size(), R"("delay_s": 0.0)");
  }
  return sim::parseScenario(text, file, seed);
}

TEST(ApfFormation, BaselineConvergesWithoutDelay) {
  for (std::uint64_t seed : {1u, 2u}) {
    EXPECT_LT(settledTriangleError(delayScenario("apf-delay.json", seed, false)), 0.005) << "seed " << seed;
  }
}

TEST(ApfFormation, WithTheDelayTheBaselineDoesNotConvergeAndTheWeightedLawDoes) {
  // The issue's definition: "does not converge" = worst error over the last 10 s at least 3 times
  // the weighted law's and at least 1.5 cm; the weighted law converges within 1 cm.
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const double weighted = settledTriangleError(delayScenario("weighted-delay.json", seed, true));
    const double baseline = settledTriangleError(delayScenario("apf-delay.json", seed, true));
    EXPECT_LT(weighted, 0.01) << "seed " << seed;
    EXPECT_GE(baseline, 3.0 * weighted) << "seed " << seed;
    EXPECT_GE(baseline, 0.015) << "seed " << seed;
  }
}

TEST(WeightedGraphFormation, LabelHashDiffersForDifferentAssignments) {
  // Four robots in the swapped square relabel; a fifth run keeps the places fixed: different labels
  // give different hashes, the same labels the same hash.
  const std::vector<Vec2> swapped{{0.8, 0.6}, {1.2, 0.6}, {0.8, 1.0}, {1.2, 1.0}};
  std::string relabel = kSquare;
  relabel.replace(relabel.find(R"("relabeling": false)"), 19, R"("relabeling": true)");
  DirectRun fixed(kSquare, swapped), relabelled(relabel, swapped);
  fixed.step(0.001);
  relabelled.step(0.001);
  auto hash = [](DirectRun& run, std::size_t k) { return run.last.at(k).at("label_hash"); };
  EXPECT_EQ(hash(fixed, 0), hash(fixed, 3));
  EXPECT_EQ(hash(relabelled, 0), hash(relabelled, 3));
  EXPECT_NE(hash(fixed, 0), hash(relabelled, 0)) << "relabelled on its first step";
}

TEST(WeightedGraphFormation, PlacesWithinDeltaAreRefusedAtReset) {
  // Places 0.1 m apart with delta 0.15 m: Eq. 3.83 has no K_ij; the controller refuses the shape.
  MOREPUCKS_EXPECT_THROW_WITH(DirectRun(R"({"shape": "custom", "offsets_m": [0, 0, 0.1, 0, 0.5, 0], "delta_m": 0.15})",
                                        {{0.5, 0.5}, {1.0, 0.5}, {1.5, 0.5}}),
                              ParameterError, "delta_m");
  MOREPUCKS_EXPECT_THROW_WITH(DirectRun(R"({"shape": "custom", "offsets_m": [0, 0, 0.15, 0, 0.5, 0], "delta_m": 0.15})",
                                        {{0.5, 0.5}, {1.0, 0.5}, {1.5, 0.5}}),
                              ParameterError, "offsets_m");
  EXPECT_NO_THROW(DirectRun(R"({"shape": "custom", "offsets_m": [0, 0, 0.16, 0, 0.5, 0], "delta_m": 0.15})",
                            {{0.5, 0.5}, {1.0, 0.5}, {1.5, 0.5}}));
}

}  // namespace
}  // namespace morepucks
