// SPDX-License-Identifier: GPL-3.0-or-later
// Chapter 4's connectivity family: the decentralised lambda_2 estimator against an eigen-solver on
// fixed graphs, the csch^2 factor, critical agents (Algorithm 3), the external laws, and the shipped
// scenarios run through the simulator (disconnecting law with and without maintenance).
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "morepucks/control/graph.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

#include "connectivity/connectivity_math.hpp"
#include "connectivity/lambda2_estimator.hpp"
#include "consensus/formation_shapes.hpp"
#include "support/test_support.hpp"

namespace morepucks {
namespace {

using namespace controllers::connectivity;

/// Runs one estimator per node on a fixed weighted graph, exchanging states with the channel's
/// one-step latency (each node integrates with the neighbours' states of the previous step).
std::vector<Lambda2Estimator> runEstimators(const Eigen::MatrixXd& a, const EstimatorGains& g, double dt_s,
                                            double duration_s, std::uint64_t seed) {
  const auto n = static_cast<std::size_t>(a.rows());
  std::vector<Lambda2Estimator> est(n, Lambda2Estimator(g));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& e : est) {
    e.reset(u(rng));
  }
  for (int k = 0; k < static_cast<int>(duration_s / dt_s); ++k) {
    std::vector<EstimatorState> sent;
    for (const auto& e : est) {
      sent.push_back(e.state());
    }
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<NeighbourState> nb;
      for (std::size_t j = 0; j < n; ++j) {
        if (a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) > 0.0) {
          nb.push_back({a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)), sent[j]});
        }
      }
      est[i].advance(dt_s, nb);
    }
  }
  return est;
}

/// The gains and the control period of the shipped scenarios: the defaults (tuned at 20 Hz) with
/// every rate five times faster at 100 Hz (the same K_p deg dt).
EstimatorGains scenarioGains() {
  EstimatorGains g;
  g.k1 = g.k3 = g.gamma = 105.0;
  g.k2 = 15.0;
  g.kp = 50.0;
  g.ki = 15.0;
  return g;
}
constexpr double kScenarioPeriod_s = 0.01;

std::vector<Vec2> randomConnectedLayout(std::mt19937_64& rng, std::size_t n, double side_m, double range_m,
                                        double min_lambda2) {
  std::uniform_real_distribution<double> u(0.0, side_m);
  for (;;) {
    std::vector<Vec2> p;
    for (std::size_t i = 0; i < n; ++i) {
      p.push_back({u(rng), u(rng)});
    }
    const auto a = control::weightedAdjacency(p, range_m, 0.1);
    if (control::fiedler(control::laplacian(a)).lambda2 > min_lambda2) {
      return p;
    }
  }
}

TEST(Lambda2Estimator, WithoutTheK4TermEveryNodeFindsLambda2AndTheNormOfEq41) {
  // Five robots of a weighted disk graph (R = 0.6 m, Delta = 0.1); the oracle is the eigen-solver.
  const auto a = control::weightedAdjacency({{0, 0}, {0.3, 0}, {0.3, 0.3}, {0.6, 0.2}, {0.1, 0.35}}, 0.6, 0.1);
  const double lambda2 = control::fiedler(control::laplacian(a)).lambda2;
  EstimatorGains g;
  g.k4 = 0.0;
  const auto est = runEstimators(a, g, 0.05, 60.0, 1);
  double norm2 = 0.0;
  for (const auto& e : est) {
    EXPECT_NEAR(e.lambda2(), lambda2, 1e-3 * lambda2);
    norm2 += e.state().v * e.state().v;
  }
  // At equilibrium |v|^2 = N (1 - k2 lambda2 / k3), not 1.
  EXPECT_NEAR(norm2, 5.0 * (1.0 - g.k2 * lambda2 / g.k3), 1e-2);
}

TEST(Lambda2Estimator, TracksTheEigenSolverOnRandomWeightedGraphsWithTheK4Term) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 6; ++trial) {
    // Sparse and dense groups of 6 in a 0.6 m disk graph with Delta = 0.1.
    const double side = trial % 2 == 0 ? 0.7 : 0.45;
    const auto p = randomConnectedLayout(rng, 6, side, 0.6, trial % 2 == 0 ? 0.3 : 2.0);
    const auto a = control::weightedAdjacency(p, 0.6, 0.1);
    const double truth = control::fiedler(control::laplacian(a)).lambda2;
    for (const auto& e :
         runEstimators(a, scenarioGains(), kScenarioPeriod_s, 30.0, static_cast<std::uint64_t>(trial))) {
      // Measured: within 12 % on sparse graphs, up to 21 % on a dense one (the k4 term and the
      // one-step latency bias the equilibrium); 25 % bounds both.
      EXPECT_NEAR(e.lambda2(), truth, 0.25 * truth) << "trial " << trial;
    }
  }
}

TEST(Lambda2Estimator, SubStepsMakeTheResultIndependentOfTheirLength) {
  const auto a = control::weightedAdjacency({{0, 0}, {0.3, 0}, {0.3, 0.3}, {0.6, 0.2}}, 0.6, 0.1);
  EstimatorGains fine;
  fine.max_substep_s = 2e-4;
  const auto x = runEstimators(a, EstimatorGains{}, 0.05, 5.0, 3);
  const auto y = runEstimators(a, fine, 0.05, 5.0, 3);
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_NEAR(x[i].lambda2(), y[i].lambda2(), 1e-6);
  }
}

TEST(Lambda2Estimator, PackAndUnpackRoundTripAndRejectMalformedMessages) {
  const EstimatorState s{0.1, -0.2, 0.3, 0.4, -0.5};
  const auto back = unpack(pack(s));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->w2, -0.5);
  EXPECT_FALSE(unpack({1.0, 2.0}));
  EXPECT_FALSE(unpack({1.0, 2.0, NAN, 0.0, 0.0}));
}

TEST(RobustCsch2, IsCsch2AboveTheThresholdAndTheCapAtOrBelowIt) {
  EXPECT_NEAR(robustCsch2(0.5, 100.0), 1.0 / std::pow(std::sinh(0.5), 2), 1e-12);
  EXPECT_EQ(robustCsch2(0.01, 100.0), 100.0);
  EXPECT_EQ(robustCsch2(0.0, 100.0), 100.0);
  EXPECT_EQ(robustCsch2(-2.0, 100.0), 100.0) << "an estimate far below the threshold must push hardest";
  double last = robustCsch2(0.001, 100.0);
  for (double x = 0.01; x < 5.0; x += 0.01) {
    EXPECT_LE(robustCsch2(x, 100.0), last);
    last = robustCsch2(x, 100.0);
  }
}

TEST(CriticalAgents, Figure46Examples) {
  const double r = 0.6, delta = 0.8;  // close within 0.48 m
  // (a) j far and alone: i and j both critical.
  EXPECT_TRUE(isCritical({0, 0}, {{0.55, 0}, {-0.2, 0}}, r, delta));
  EXPECT_TRUE(isCritical({0.55, 0}, {{0, 0}}, r, delta));
  // (e) j far but a common close neighbour k bridges them: neither is critical.
  EXPECT_FALSE(isCritical({0, 0}, {{0.55, 0}, {0.27, 0.1}}, r, delta));
  EXPECT_FALSE(isCritical({0.55, 0}, {{0, 0}, {0.27, 0.1}}, r, delta));
  // Only close neighbours: never critical.
  EXPECT_FALSE(isCritical({0, 0}, {{0.3, 0}, {0, 0.4}}, r, delta));
}

TEST(CriticalAgents, IsolationIsSymmetricOnRandomLayouts) {
  // Definition 4.3's symmetry: i sees j isolated exactly when j sees i isolated; checked against a
  // brute-force reading of Definition 4.2 on the whole layout.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.2);
  const double r = 0.6, delta = 0.8;
  int isolated_pairs = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Vec2> p;
    for (int i = 0; i < 7; ++i) {
      p.push_back({u(rng), u(rng)});
    }
    const auto seen = [&](std::size_t i) {
      std::vector<std::size_t> ids;
      std::vector<Vec2> pos;
      for (std::size_t j = 0; j < p.size(); ++j) {
        if (j != i && distance(p[i], p[j]) <= r) {
          ids.push_back(j);
          pos.push_back(p[j]);
        }
      }
      std::vector<std::size_t> iso;
      for (std::size_t k : isolatedNeighbours(p[i], pos, r, delta)) {
        iso.push_back(ids[k]);
      }
      return iso;
    };
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto iso = seen(i);
      for (std::size_t j = 0; j < p.size(); ++j) {
        if (j == i || distance(p[i], p[j]) > r) {
          continue;
        }
        bool brute = distance(p[i], p[j]) > delta * r;
        for (std::size_t k = 0; k < p.size() && brute; ++k) {
          brute = !(k != i && k != j && distance(p[k], p[i]) <= delta * r && distance(p[k], p[j]) <= delta * r);
        }
        const bool got = std::find(iso.begin(), iso.end(), j) != iso.end();
        EXPECT_EQ(got, brute) << "trial " << trial;
        const auto back = seen(j);
        EXPECT_EQ(got, std::find(back.begin(), back.end(), i) != back.end()) << "trial " << trial;
        isolated_pairs += got ? 1 : 0;
      }
    }
  }
  EXPECT_GT(isolated_pairs, 20) << "the layouts must exercise isolation";
}

TEST(ExternalLaws, DisconnectingLawPointsAtEquallySpacedAngles) {
  for (std::size_t i = 1; i <= 6; ++i) {
    const Vec2 u = disconnectingVelocity(i, 6, 0.05);
    EXPECT_NEAR(norm(u), 0.05, 1e-12);
    EXPECT_NEAR(std::atan2(u.y, u.x), std::remainder(2.0 * M_PI * static_cast<double>(i) / 7.0, 2.0 * M_PI), 1e-12);
  }
}

TEST(ExternalLaws, ObstacleRepulsionIsOutwardAndBounded) {
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.0, 0.75}, 0.05});
  arena.obstacles.push_back(CircleObstacle{{1.2, 0.75}, 0.05});
  EXPECT_EQ(norm(obstacleRepulsion(arena, {0.5, 0.5}, 0.1, 0.1)), 0.0) << "out of influence";
  const Vec2 u = obstacleRepulsion(arena, {1.0, 0.83}, 0.1, 0.1);
  EXPECT_NEAR(u.x, 0.0, 1e-6);
  EXPECT_NEAR(u.y, 0.1 * (0.1 - 0.03) / 0.1, 1e-6);
  EXPECT_LE(norm(obstacleRepulsion(arena, {1.1, 0.75}, 0.1, 0.1)), 0.1 + 1e-12);
  EXPECT_LE(norm(obstacleRepulsion(arena, {1.0, 0.801}, 0.1, 0.1)), 0.1 + 1e-12);
}

TEST(ExternalLaws, WithoutApproachRemovesThePullIntoAnObstacleByClosenessAndKeepsTheRest) {
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.0, 0.75}, 0.05});
  const Vec2 pull{0.05, -0.2};  // towards the obstacle below (-y) and sideways (+x)
  // Out of influence (d = 0.15 > 0.1): unchanged.
  const Vec2 far = withoutApproach(arena, {1.0, 0.95}, 0.1, pull);
  EXPECT_EQ(far.x, pull.x);
  EXPECT_EQ(far.y, pull.y);
  // Half-way into the influence band (d = 0.05): half of the inward part is gone, the tangent kept.
  const Vec2 half = withoutApproach(arena, {1.0, 0.85}, 0.1, pull);
  EXPECT_NEAR(half.x, 0.05, 1e-6);
  EXPECT_NEAR(half.y, -0.1, 1e-6);
  // At the surface: nothing of it left.
  const Vec2 at = withoutApproach(arena, {1.0, 0.8}, 0.1, pull);
  EXPECT_NEAR(at.y, 0.0, 1e-6);
  EXPECT_NEAR(at.x, 0.05, 1e-6);
  // Moving away from the obstacle is never changed.
  const Vec2 away = withoutApproach(arena, {1.0, 0.81}, 0.1, Vec2{0.0, 0.2});
  EXPECT_EQ(away.y, 0.2);
}

/// Runs `sim` to `duration_s` and returns the smallest gap between an e-puck body (radius 0.035 m)
/// and the round obstacle (`centre`, `radius_m`), from the true poses every `step_s`.
double minBodyClearance(sim::Simulator& sim, Vec2 centre, double radius_m, double duration_s, double step_s) {
  double clearance_m = 1.0;
  for (double t = step_s; t <= duration_s; t += step_s) {
    sim.runUntil(t);
    for (const auto& r : sim.robots()) {
      clearance_m = std::min(clearance_m, distance(r.body.pose().position(), centre) - radius_m - 0.035);
    }
  }
  return clearance_m;
}

TEST(ConnectivityMaintenance, ObstaclePriorityKeepsAPulledEpuckOutOfTheObstacle) {
  // Two e-pucks meet by rendezvous across a round obstacle in the way (no physical obstacles:
  // collisions off, as on the simulated arena). With the bounded push only added to the 0.2 m/s
  // pull, the bodies went into it; with obstacle_priority (the default) they stay outside.
  const auto run = [](bool priority) {
    const auto s = sim::parseScenario(std::string(R"({"duration_s": 20, "collisions": false,
        "arena": {"width_m": 2.0, "height_m": 1.5, "obstacles": [{"circle": {"center_m": [1.0, 0.75], "radius_m": 0.08}}]},
        "channel": {"sensing_range_m": 1.0},
        "defaults": {"model": {"type": "epuck"}, "controller": {"name": "connectivity_maintenance",
          "params": {"external": "rendezvous", "consensus_gain_1_s": 2.0, "maintenance": "off",
                     "obstacle_influence_m": 0.12, "obstacle_speed_m_s": 0.08, "obstacle_priority": )") +
                                          (priority ? "true" : "false") + R"(}}},
        "robots": [{"id": 1, "pose": [0.7, 0.76, 0]}, {"id": 2, "pose": [1.3, 0.74, 3.14159]}]})",
                                      "t");
    sim::Simulator sim(s);
    return minBodyClearance(sim, {1.0, 0.75}, 0.08, 20.0, 0.1);
  };
  EXPECT_LT(run(false), -0.01) << "the plain sum lets the bodies into the obstacle";
  EXPECT_GT(run(true), 0.0) << "with priority the bodies stay out";
}

TEST(ExternalLaws, AMarginMakesTheObstaclesThatMuchLargerForThePushAndThePriority) {
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.0, 0.75}, 0.05});
  // 0.09 m from the surface with a 0.04 m margin is 0.05 m from the larger one: the same push as a
  // point 0.05 m from the surface without the margin, and none where the margin puts it out of reach.
  const Vec2 with = obstacleRepulsion(arena, {1.0, 0.89}, 0.1, 0.1, 0.04);
  const Vec2 plain = obstacleRepulsion(arena, {1.0, 0.85}, 0.1, 0.1);
  EXPECT_NEAR(with.y, 0.05, 1e-6);
  EXPECT_NEAR(with.y, plain.y, 1e-9);
  EXPECT_EQ(norm(obstacleRepulsion(arena, {1.0, 0.95}, 0.1, 0.1, 0.04)), 0.0) << "0.14 m: beyond 0.1 + 0.04";
  // The priority removes the whole pull inwards at the larger surface, 0.04 m out.
  const Vec2 at = withoutApproach(arena, {1.0, 0.84}, 0.1, Vec2{0.05, -0.2}, 0.04);
  EXPECT_NEAR(at.y, 0.0, 1e-6);
  EXPECT_NEAR(at.x, 0.05, 1e-6);
}

TEST(ConnectivityMaintenance, AnObstacleMarginOfTheBodysReachKeepsTheWholeEpuckOut) {
  // The arena experiment's layout (thesis-connectivity.json) in the simulator: 4 e-pucks meet past an
  // obstacle they are not allowed to touch (collisions off: only the controller keeps them off it).
  // The priority acts on the controlled point, 3 cm ahead of a 3.5 cm body: without a margin a body
  // grazes the obstacle; with the body's reach (0.065 m) as the margin the whole body stays out.
  const auto run = [](double margin_m) {
    const auto s = sim::parseScenario(std::string(R"({"duration_s": 40, "collisions": false, "control_period_s": 0.05,
        "arena": {"width_m": 2.0, "height_m": 1.5, "obstacles": [{"circle": {"center_m": [1.0, 0.93], "radius_m": 0.05}}]},
        "channel": {"sensing_range_m": 0.6, "communication_range_m": 0.6, "weight_threshold": 0.1},
        "defaults": {"model": {"type": "epuck"}, "controller": {"name": "connectivity_maintenance",
          "params": {"external": "rendezvous", "consensus_gain_1_s": 0.3, "maintenance": "standard",
                     "epsilon_tilde": 0.3, "connectivity_gain": 0.1, "max_speed_m_s": 0.08,
                     "obstacle_influence_m": 0.12, "obstacle_speed_m_s": 0.08, "k1": 10.5, "k2": 1.5,
                     "k3": 10.5, "gamma": 10.5, "kp": 5, "ki": 1.5, "separation_m": 0.2,
                     "separation_speed_m_s": 0.2, "obstacle_margin_m": )") +
                                          std::to_string(margin_m) + R"(}}},
        "robots": [{"id": 1, "pose": [0.72, 0.75, 1.2]}, {"id": 2, "pose": [1.0, 0.47, 2.6]},
                   {"id": 3, "pose": [1.28, 0.75, -2.0]}, {"id": 4, "pose": [1.0, 1.08, -1.5]}]})",
                                      "t");
    sim::Simulator sim(s);
    const double clearance_m = minBodyClearance(sim, {1.0, 0.93}, 0.05, 40.0, 0.05);
    return std::make_pair(clearance_m, sim.spread());
  };
  const auto [plain_m, plain_spread_m] = run(0.0);
  const auto [reach_m, reach_spread_m] = run(0.065);
  EXPECT_LT(plain_m, 0.0) << "without a margin a body grazes the obstacle";
  EXPECT_GT(reach_m, 0.0) << "with the body's reach as the margin no body touches it";
  EXPECT_LT(reach_spread_m, 0.15) << "and the robots still meet";
  EXPECT_LT(plain_spread_m, 0.15);
}

TEST(ExternalLaws, SeparationRepulsionIsAlongTheCentresLinearAndBounded) {
  EXPECT_EQ(norm(separationRepulsion({1.0, 1.0}, {{1.3, 1.0}}, 0.2, 0.1)), 0.0) << "beyond the range";
  EXPECT_EQ(norm(separationRepulsion({1.0, 1.0}, {{1.05, 1.0}}, 0.0, 0.1)), 0.0) << "off";
  const Vec2 u = separationRepulsion({1.0, 1.0}, {{1.0, 1.05}}, 0.2, 0.1);
  EXPECT_NEAR(u.x, 0.0, 1e-12);
  EXPECT_NEAR(u.y, -0.1 * (0.2 - 0.05) / 0.2, 1e-12);
  // Two robots on opposite sides at equal distance cancel; three crowding from one side are capped.
  EXPECT_NEAR(norm(separationRepulsion({1.0, 1.0}, {{1.1, 1.0}, {0.9, 1.0}}, 0.2, 0.1)), 0.0, 1e-12);
  const Vec2 crowd = separationRepulsion({1.0, 1.0}, {{1.01, 1.0}, {1.01, 1.01}, {1.01, 0.99}}, 0.2, 0.1);
  EXPECT_NEAR(norm(crowd), 0.1, 1e-12);
  EXPECT_LT(crowd.x, 0.0);
  EXPECT_EQ(norm(separationRepulsion({1.0, 1.0}, {{1.0, 1.0}}, 0.2, 0.1)), 0.0) << "coincident: no direction";
}

double formationErrorOf(const Vec2 shift_of_2, const Vec2 alpha) {
  const auto& reg = control::ControllerRegistry::instance();
  auto f = reg.create(
      "connectivity_maintenance",
      reg.resolve("connectivity_maintenance", {{"external", std::string("formation")}, {"formation_radius_m", 0.2}}));
  control::ResetContext ctx;
  ctx.self = RobotId{1};
  ctx.group = {RobotId{1}, RobotId{2}, RobotId{3}};
  f->reset(ctx);
  const auto slots = controllers::formationOffsets("ring", 3, 0.2, 0.0, 0.0, {});
  const Vec2 p1 = slots[0] + alpha, p2 = slots[1] + alpha + shift_of_2, p3 = slots[2] + alpha;
  control::ControlInput in;
  in.self = RobotId{1};
  in.pose = {p1.x, p1.y, 0.0};
  in.sensing_range_m = 0.6;
  in.weight_threshold = 0.1;
  in.neighbours = {{RobotId{2}, {p2.x, p2.y, 0.0}, {}, 0.0, distance(p1, p2)},
                   {RobotId{3}, {p3.x, p3.y, 0.0}, {}, 0.0, distance(p1, p3)}};
  for (const auto& d : f->step(in).diagnostics) {
    if (d.name == "formation_error_m") {
      return d.value;
    }
  }
  ADD_FAILURE() << "no formation_error_m";
  return NAN;
}

TEST(ExternalLaws, FormationErrorVanishesAtTheShapeShiftedByAlphaAndMeasuresADisplacement) {
  EXPECT_NEAR(formationErrorOf({0.0, 0.0}, {1.0, 0.7}), 0.0, 1e-12) << "p = pbar + alpha 1";
  EXPECT_NEAR(formationErrorOf({0.0, 0.0}, {0.4, 1.1}), 0.0, 1e-12);
  EXPECT_NEAR(formationErrorOf({0.03, -0.04}, {1.0, 0.7}), 0.05, 1e-12) << "one neighbour 5 cm off its slot";
}

struct RunSummary {
  double lambda2_min = 1e9;
  double disconnected_at_s = -1.0;
  std::vector<double> relative_errors;  ///< every robot's |estimate - truth| / truth from 5 s on
};

/// Runs a shipped scenario, computing the true weighted lambda_2 from the true positions (an oracle
/// independent of the estimator) and comparing every robot's lambda2_estimate to it.
RunSummary runShipped(const std::string& name, std::uint64_t seed) {
  const sim::Scenario s = sim::loadScenario(test::sourcePath("config/scenarios/thesis/" + name), seed);
  sim::Simulator sim(s);
  RunSummary out;
  while (!sim.finished()) {
    const bool tick = sim.controlTickDue();
    sim.step();
    if (!tick) {
      continue;
    }
    const auto a = control::weightedAdjacency(sim.activePositions(), 0.6, 0.1);
    const double truth = control::fiedler(control::laplacian(a)).lambda2;
    out.lambda2_min = std::min(out.lambda2_min, truth);
    if (control::connectedComponents(a) > 1 && out.disconnected_at_s < 0.0) {
      out.disconnected_at_s = sim.time_s();
    }
    if (sim.time_s() >= 5.0 && truth > 1e-9) {
      for (const auto& r : sim.robots()) {
        for (const auto& d : r.diagnostics) {
          if (d.name == "lambda2_estimate") {
            out.relative_errors.push_back(std::abs(d.value - truth) / truth);
          }
        }
      }
    }
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

TEST(ConnectivityScenarios, WithoutMaintenanceTheDisconnectingLawSplitsTheGroup) {
  for (std::uint64_t seed : {1, 2}) {
    const auto r = runShipped("connectivity-disconnecting-off.json", seed);
    EXPECT_GT(r.disconnected_at_s, 0.0) << "seed " << seed;
    EXPECT_LT(r.disconnected_at_s, 20.0) << "seed " << seed;
  }
}

TEST(ConnectivityScenarios, StandardMaintenanceKeepsLambda2AndTheEstimateFollowsIt) {
  for (std::uint64_t seed : {1, 2}) {
    const auto r = runShipped("connectivity-disconnecting.json", seed);
    EXPECT_LT(r.disconnected_at_s, 0.0) << "seed " << seed;
    EXPECT_GT(r.lambda2_min, 0.5) << "seed " << seed;
    EXPECT_LE(median(r.relative_errors), 0.2) << "seed " << seed;
  }
}

TEST(ConnectivityScenarios, SelectiveMaintenanceKeepsTheGroupConnected) {
  for (std::uint64_t seed : {1, 2}) {
    const auto r = runShipped("connectivity-disconnecting-selective.json", seed);
    EXPECT_LT(r.disconnected_at_s, 0.0) << "seed " << seed;
    EXPECT_GT(r.lambda2_min, 0.0) << "seed " << seed;
  }
}

TEST(ConnectivityScenarios, LagrangianAgentsMeetAndStayConnected) {
  const sim::Scenario s =
      sim::loadScenario(test::sourcePath("config/scenarios/thesis/connectivity-lagrangian.json"), 1);
  sim::Simulator sim(s);
  const double start = sim.spread();
  double lambda2_min = 1e9;
  while (!sim.finished()) {
    sim.step();
    const auto a = control::weightedAdjacency(sim.activePositions(), 0.6, 0.1);
    lambda2_min = std::min(lambda2_min, control::fiedler(control::laplacian(a)).lambda2);
  }
  EXPECT_LT(sim.spread(), 0.5 * start) << "Fig. 4.16: the largest distance to the centroid halves";
  EXPECT_GT(lambda2_min, 0.0);
}

/// Sorted pairwise distances of the robots, against the closed form of a regular hexagon of radius r
/// (6 sides r, 6 short diagonals r sqrt 3, 3 long diagonals 2 r): independent of the slot order,
/// the phase and the common offset alpha.
double hexagonShapeError(const std::vector<Vec2>& p, double r) {
  std::vector<double> d;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      d.push_back(distance(p[i], p[j]));
    }
  }
  std::sort(d.begin(), d.end());
  std::vector<double> want(6, r);
  want.insert(want.end(), 6, r * std::sqrt(3.0));
  want.insert(want.end(), 3, 2.0 * r);
  double worst = 0.0;
  for (std::size_t k = 0; k < d.size() && k < want.size(); ++k) {
    worst = std::max(worst, std::abs(d[k] - want[k]));
  }
  return d.size() == want.size() ? worst : INFINITY;
}

TEST(ConnectivityScenarios, HexagonFormationReachesPbarPlusAlphaAndStaysConnected) {
  // Eqs. 4.90/4.95 with the standard maintenance among obstacles: the bias b must cancel the
  // connectivity term at the shape so that p -> pbar + alpha 1 (the issue's formation goal).
  for (std::uint64_t seed : {1, 2}) {
    sim::Scenario s = sim::loadScenario(test::sourcePath("config/scenarios/thesis/connectivity-hexagon.json"), seed);
    s.duration_s = 15.0;
    sim::Simulator sim(s);
    const double start = hexagonShapeError(sim.activePositions(), 0.25);
    double lambda2_min = 1e9;
    while (!sim.finished()) {
      sim.step();
      const auto a = control::weightedAdjacency(sim.activePositions(), 0.6, 0.1);
      lambda2_min = std::min(lambda2_min, control::fiedler(control::laplacian(a)).lambda2);
    }
    double reported = 0.0;
    for (const auto& r : sim.robots()) {
      for (const auto& d : r.diagnostics) {
        if (d.name == "formation_error_m") {
          reported = std::max(reported, d.value);
        }
      }
    }
    EXPECT_GT(lambda2_min, 0.0) << "seed " << seed;
    EXPECT_GT(start, 0.05) << "seed " << seed << ": the start is not already the hexagon";
    EXPECT_LT(hexagonShapeError(sim.activePositions(), 0.25), 0.01) << "seed " << seed;
    EXPECT_LT(reported, 0.01) << "seed " << seed;
  }
}

TEST(ConnectivityScenarios, ACappedConnectivityTermIsStillCancelledByTheFormationBias) {
  // The hexagon without obstacles and with the connectivity term capped at 0.12 m/s, below the
  // 0.13 m/s it keeps at the formation (where the bias cancels it). A bias of the uncapped size left
  // the formation centimetres off (9 cm on two of six shipped seeds, whose term reached the 0.2 m/s
  // cap); scaled as the term was capped, the bias cancels it and the hexagon forms.
  auto doc =
      nlohmann::json::parse(test::readFile(test::sourcePath("config/scenarios/thesis/connectivity-hexagon.json")));
  doc["random_obstacles"]["count"] = 0;
  doc["defaults"]["controller"]["params"]["max_speed_m_s"] = 0.12;
  for (std::uint64_t seed : {1, 2}) {
    const sim::Scenario s = sim::parseScenario(doc.dump(), "hexagon, term capped at 0.12 m/s", seed);
    sim::Simulator sim(s);
    double uc_max = 0.0;
    while (!sim.finished()) {
      sim.step();
      for (const auto& r : sim.robots()) {
        for (const auto& d : r.diagnostics) {
          if (d.name == "uc_norm") uc_max = std::max(uc_max, d.value);
        }
      }
    }
    EXPECT_NEAR(uc_max, 0.12, 1e-9) << "seed " << seed << ": the term was capped";
    EXPECT_LT(hexagonShapeError(sim.activePositions(), 0.25), 1e-3) << "seed " << seed;
  }
}

TEST(ConnectivityScenarios, RendezvousAmongObstaclesMeetsConnected) {
  const auto r = runShipped("connectivity-rendezvous-obstacles.json", 2);
  EXPECT_LT(r.disconnected_at_s, 0.0);
  const sim::Scenario s =
      sim::loadScenario(test::sourcePath("config/scenarios/thesis/connectivity-rendezvous-obstacles.json"), 2);
  sim::Simulator sim(s);
  sim.runUntil(s.duration_s);
  EXPECT_LT(sim.spread(), 0.15);
}

}  // namespace
}  // namespace morepucks
