// SPDX-License-Identifier: GPL-3.0-or-later
// Large swarms: a run is bit-identical on one thread and on several, the compact log format holds
// the same rows as plain CSV, and random starts place 10 000 robots.
#include <cmath>
#include <filesystem>
#include <limits>
#include <variant>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "morepucks/log/line_reader.hpp"
#include "morepucks/log/log_format.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/sim/closest_approach.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/sim_runner.hpp"
#include "morepucks/sim/simulator.hpp"
#include "morepucks/sim/spatial_grid.hpp"
#include "morepucks/sim/worker_pool.hpp"

#include "support/test_support.hpp"

namespace morepucks::sim {
namespace {

/// 301 e-pucks (an odd number: slices of unequal size) at the swarm scenarios' density with proximity sensors,
/// measurement and process noise and a lossy channel: every part of a step that the threads share.
std::string swarm(const std::string& channel_extra, const std::string& logging = "") {
  return fmt::format(
      R"({{"name": "swarm-300", "arena": {{"width_m": 12.2, "height_m": 9.2}}, "duration_s": 2.0, "dt_s": 0.005,
          "control_period_s": 0.05, "log_period_s": 0.05, "seed": 7, {}
          "channel": {{"sensing_range_m": 0.8, "loss_probability": 0.1 {}}},
          "noise": {{"measurement_position_m": 0.0005, "measurement_theta_rad": 0.005,
                     "process_position_m_sqrt_s": 0.001, "process_theta_rad_sqrt_s": 0.01}},
          "defaults": {{"model": {{"type": "epuck"}},
                        "controller": {{"name": "consensus_rendezvous", "params": {{"max_speed_m_s": 0.1}}}}}},
          "random_start": {{"count": 301, "min_separation_m": 0.1, "margin_m": 0.15}}}})",
      logging, channel_extra);
}

void run(const Scenario& s, const std::string& dir, std::size_t threads) {
  SimulationOptions o;
  o.out_dir = dir;
  o.progress = false;
  o.console_log = false;
  o.plot = false;
  o.threads = threads;
  runSimulation(s, o);
}

/// metrics.json without what depends on the wall clock.
nlohmann::json metricsOf(const std::string& dir) {
  auto m = nlohmann::json::parse(test::readFile(dir + "/metrics.json"));
  m.erase("wall_time_s");
  m.erase("real_time_factor");
  return m;
}

// 2 500 bodies placed overlapping (centres 5 cm apart at least, bodies 7 cm across) and left to
// the collisions alone: the sweep runs in strips (several hundred bodies each) on both threads,
// parts them as the single sweep does, and gives the same positions on one thread and on two.
TEST(SwarmScale, CollisionStripsPartAPackedGroupTheSameOnAnyThreads) {
  const Scenario s = parseScenario(
      R"({"arena": {"width_m": 6.0, "height_m": 6.0}, "duration_s": 1.0, "dt_s": 0.005, "channel": {"sensing_range_m": 0.1},
          "defaults": {"model": {"type": "epuck"}, "controller": {"name": "stop"}},
          "random_start": {"count": 2500, "min_separation_m": 0.05, "margin_m": 0.15}})",
      "packed.json");
  Simulator one(s, 1);
  Simulator two(s, 2);
  SpatialGrid grid;
  ASSERT_LT(minimumPairDistance(one.activePositions(), grid), 0.06) << "the start overlaps";
  one.runUntil(1.0);
  two.runUntil(1.0);
  const std::vector<Vec2> a = one.activePositions();
  EXPECT_GT(minimumPairDistance(a, grid), 0.07 - 1e-6) << "parted: the bodies (0.035 m radius) only touch";
  EXPECT_TRUE(a == two.activePositions()) << "one thread and two: the same positions";
}

TEST(SwarmScale, TwoThreadsGiveTheOneThreadRunBitForBit) {
  test::TempDir dir;
  // Symmetric loss: views are taken in the slices; independent loss: on the calling thread.
  for (const std::string extra : {", \"symmetric_loss\": true", ""}) {
    const Scenario s = parseScenario(swarm(extra), "swarm.json");
    const std::string one = dir.file("one" + std::to_string(extra.size()));
    const std::string two = dir.file("two" + std::to_string(extra.size()));
    run(s, one, 1);
    run(s, two, 2);
    for (const char* f : {"/trajectory.csv", "/diagnostics.csv", "/events.csv"}) {
      const std::string a = test::readFile(one + f);
      if (std::string(f) != "/events.csv") {  // (no events in this run: its header only)
        EXPECT_GT(a.size(), 1000U) << f;
      }
      EXPECT_TRUE(a == test::readFile(two + f)) << f << " differs between 1 and 2 threads" << extra;
    }
    EXPECT_EQ(metricsOf(one), metricsOf(two)) << extra;
  }
}

// A group large enough that every loop runs in slices (the robots' motion above 2 048 robots, the
// closest-pair rows, the log rows), briefly: the same bit for bit.
TEST(SwarmScale, ALargeGroupIsTheSameOnTwoThreads) {
  test::TempDir dir;
  const Scenario s = parseScenario(
      R"({"name": "swarm-4101", "arena": {"width_m": 45.4, "height_m": 34.0}, "duration_s": 0.3, "dt_s": 0.005,
          "control_period_s": 0.05, "log_period_s": 0.05, "seed": 3,
          "channel": {"sensing_range_m": 0.8, "loss_probability": 0.05, "symmetric_loss": true},
          "noise": {"measurement_position_m": 0.0005, "process_position_m_sqrt_s": 0.001},
          "defaults": {"model": {"type": "epuck"}, "controller": {"name": "consensus_rendezvous"}},
          "random_start": {"count": 4101, "min_separation_m": 0.1, "margin_m": 0.15}})",
      "swarm-4101.json");
  run(s, dir.file("one"), 1);
  run(s, dir.file("two"), 2);
  for (const char* f : {"/trajectory.csv", "/diagnostics.csv"}) {
    EXPECT_TRUE(test::readFile(dir.file("one") + f) == test::readFile(dir.file("two") + f)) << f;
  }
  EXPECT_EQ(metricsOf(dir.file("one")), metricsOf(dir.file("two")));
}

// The runner checks the closest approaches only where they could be new, and then only near the
// minima so far: the same values as every pair at every step (the oracle here, by brute force).
TEST(SwarmScale, ClosestApproachesAreThoseOfEveryPairAtEveryStep) {
  test::TempDir dir;
  const Scenario s = parseScenario(
      R"({"arena": {"width_m": 2.0, "height_m": 1.5}, "duration_s": 6.0, "dt_s": 0.005, "seed": 4,
          "channel": {"sensing_range_m": 0.8},
          "defaults": {"model": {"type": "epuck", "lookahead_m": 0.03},
                       "controller": {"name": "consensus_rendezvous", "params": {"max_speed_m_s": 0.12}}},
          "random_start": {"count": 40, "min_separation_m": 0.1, "margin_m": 0.15}})",
      "close.json");
  run(s, dir.file("run"), 1);
  const auto m = metricsOf(dir.file("run"));
  Simulator sim(s);
  WorkerPool pool(2);
  ClosestApproach tracker;
  double body = std::numeric_limits<double>::infinity();
  double body_t = 0.0;
  double point = std::numeric_limits<double>::infinity();
  const auto check = [&] {
    std::vector<Vec2> centres;
    std::vector<Vec2> points;
    for (const auto& r : sim.robots()) {
      const Pose2D& p = r.body.pose();
      centres.push_back(p.position());
      points.push_back(p.position() + 0.03 * Vec2{std::cos(p.theta_rad), std::sin(p.theta_rad)});
    }
    const double d = minimumPairwiseDistance(centres);
    if (d < body) {
      body = d;
      body_t = sim.time_s();
    }
    point = std::min(point, minimumPairwiseDistance(points));
    tracker.update(sim.robots(), sim.time_s(), pool);
    ASSERT_EQ(tracker.bodies_m(), body) << "t = " << sim.time_s();
    ASSERT_EQ(tracker.bodiesAt_s(), body_t);
    ASSERT_EQ(tracker.points_m(), point);
  };
  check();
  while (!sim.finished()) {
    sim.step();
    check();
  }
  EXPECT_LT(tracker.fullChecks(), sim.steps() / 2) << "most steps measure only the pairs near the minima";
  EXPECT_GT(tracker.fullChecks(), 1U);
  EXPECT_LT(body, 0.074) << "the robots met: the bodies touched";
  EXPECT_NEAR(m.at("min_inter_robot_distance_m").get<double>(), body, 1e-15);
  EXPECT_DOUBLE_EQ(m.at("min_inter_robot_distance_t_s").get<double>(), body_t);
  EXPECT_NEAR(m.at("min_controlled_point_distance_m").get<double>(), point, 1e-15);
}

TEST(SwarmScale, CompressedLogsHoldThePlainLogsRows) {
  test::TempDir dir;
  run(parseScenario(swarm(""), "plain.json"), dir.file("plain"), 2);
  const Scenario gz = parseScenario(swarm("", R"("logging": {"format": "csv.gz"},)"), "gz.json");
  EXPECT_EQ(gz.log_format, log::LogFormat::csv_gz);
  run(gz, dir.file("gz"), 2);
  for (const char* f : {"trajectory.csv", "diagnostics.csv", "events.csv"}) {
    EXPECT_FALSE(std::filesystem::exists(dir.file(std::string("gz/") + f))) << f;
    const std::string found = log::findLogFile(dir.file("gz"), f);
    EXPECT_EQ(found, dir.file(std::string("gz/") + f + ".gz"));
    EXPECT_TRUE(log::readCompleteLines(found) == test::readFile(dir.file(std::string("plain/") + f))) << f;
  }
  const auto plain_size = std::filesystem::file_size(dir.file("plain/trajectory.csv"));
  EXPECT_LT(std::filesystem::file_size(dir.file("gz/trajectory.csv.gz")), plain_size / 2);
  // A plain run into the same folder removes the compressed logs (they would be read first).
  SimulationOptions o;
  o.out_dir = dir.file("gz");
  o.progress = false;
  o.console_log = false;
  o.plot = false;
  o.overwrite = true;
  runSimulation(parseScenario(swarm(""), "plain.json"), o);
  EXPECT_FALSE(std::filesystem::exists(dir.file("gz/trajectory.csv.gz")));
  EXPECT_EQ(log::findLogFile(dir.file("gz"), "trajectory.csv"), dir.file("gz/trajectory.csv"));
}

TEST(SwarmScale, AnUnknownLogFormatIsAConfigErrorNamingIt) {
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(swarm("", R"("logging": {"format": "hdf5"},)"), "bad.json"), ConfigError,
                              "/logging/format");
}

TEST(SwarmScale, RandomStartPlacesTenThousandRobotsApart) {
  const Scenario s = parseScenario(
      R"({"arena": {"width_m": 70.8, "height_m": 53.1}, "channel": {"sensing_range_m": 0.8},
          "defaults": {"controller": {"name": "consensus_rendezvous"}},
          "random_start": {"count": 10000, "min_separation_m": 0.1, "margin_m": 0.15}})",
      "swarm-10000.json");
  ASSERT_EQ(s.robots.size(), 10000U);
  std::vector<Vec2> starts;
  for (const auto& r : s.robots) {
    starts.push_back(r.initial_pose.position());
    EXPECT_GE(r.initial_pose.x_m, 0.15);
    EXPECT_LE(r.initial_pose.y_m, 53.1 - 0.15);
  }
  SpatialGrid grid;
  EXPECT_GE(minimumPairDistance(starts, grid), 0.1);
}

TEST(SwarmScale, RandomObstaclesPlaceTenThousandAndTheStartsKeepClear) {
  const Scenario s = parseScenario(
      R"({"arena": {"width_m": 70.8, "height_m": 53.1}, "channel": {"sensing_range_m": 0.8},
          "defaults": {"controller": {"name": "consensus_rendezvous"}},
          "random_obstacles": {"count": 10000, "radius_m": [0.05, 0.1], "clearance_m": 0.15},
          "random_start": {"count": 1000, "min_separation_m": 0.1, "margin_m": 0.15}})",
      "obstacles.json");
  ASSERT_EQ(s.arena.obstacles.size(), 10000U);
  std::vector<Vec2> centres;
  for (const auto& o : s.arena.obstacles) {
    centres.push_back(std::get<CircleObstacle>(o).center_m);
  }
  SpatialGrid grid;
  EXPECT_GE(minimumPairDistance(centres, grid), 0.05 + 0.05 + 0.15) << "each clear of the others";
  for (const auto& r : s.robots) {  // every obstacle for every robot: the oracle
    EXPECT_GT(s.arena.distanceToObstacles(r.initial_pose.position()), 0.15);
  }
}

}  // namespace
}  // namespace morepucks::sim
