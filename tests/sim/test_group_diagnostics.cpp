// SPDX-License-Identifier: GPL-3.0-or-later
// The group graph of a control tick (closed forms for two robots), the diagnostics aggregates
// computed by hand, and a simulation that writes diagnostics.csv and the graph metrics.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/sim/group_diagnostics.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/sim_runner.hpp"

#include "support/test_support.hpp"

namespace morepucks::sim {
namespace {

ChannelConfig rangeOf(double r) {
  ChannelConfig c;
  c.sensing_range_m = r;
  c.weight_threshold = 0.1;
  return c;
}

TEST(GroupGraph, TwoRobotsMatchTheClosedForm) {
  const double sigma2 = 0.3 * 0.3 / (2.0 * std::log(10.0));  // exp(-R^2 / 2 sigma^2) = 0.1
  const GroupGraph near = groupGraph({{0.5, 0.5}, {0.7, 0.5}}, rangeOf(0.3));
  ASSERT_TRUE(near.lambda2_true.has_value());
  EXPECT_NEAR(*near.lambda2_true, 2.0 * std::exp(-0.04 / (2.0 * sigma2)), 1e-12);
  EXPECT_EQ(near.components, 1);
  const GroupGraph far = groupGraph({{0.5, 0.5}, {0.9, 0.5}}, rangeOf(0.3));
  EXPECT_NEAR(*far.lambda2_true, 0.0, 1e-12);
  EXPECT_EQ(far.components, 2);
  const GroupGraph unlimited = groupGraph({{0.5, 0.5}, {1.9, 1.4}}, ChannelConfig{});
  EXPECT_FALSE(unlimited.lambda2_true.has_value()) << "no weight law without a range";
  EXPECT_EQ(unlimited.components, 1);
  EXPECT_FALSE(groupGraph({{1, 1}}, rangeOf(0.3)).lambda2_true.has_value());
}

TEST(DiagnosticsRecorder, AggregatesByHand) {
  test::TempDir dir;
  nlohmann::json m;
  {
    DiagnosticsRecorder rec(dir.file("d.csv"), false);
    const std::vector<control::Diagnostic> a0{{"err", 1.0}}, b0{{"err", 3.0}, {"uc_norm", 2.0}};
    const std::vector<control::Diagnostic> a1{{"err", 5.0}}, b1{{"err", 7.0}};
    rec.tick(0.0, 0.05, {{RobotId{1}, &a0}, {RobotId{2}, &b0}}, GroupGraph{0.4, 1, {}});
    rec.tick(0.05, 0.05, {{RobotId{1}, &a1}, {RobotId{2}, &b1}}, GroupGraph{0.2, 2, {}});
    rec.flush();
    rec.addToMetrics(m);
  }
  const auto& err = m.at("diagnostics").at("err");
  EXPECT_DOUBLE_EQ(err.at("mean").get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(err.at("max").get<double>(), 7.0);
  EXPECT_DOUBLE_EQ(err.at("min").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(err.at("final").get<double>(), 6.0);  // the two robots at the last tick
  EXPECT_NEAR(err.at("integral").get<double>(), (1.0 + 3.0 + 5.0 + 7.0) * 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(m.at("diagnostics").at("uc_norm").at("final").get<double>(), 2.0);  // its last tick
  EXPECT_DOUBLE_EQ(m.at("diagnostics").at("lambda2_true").at("mean").get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(m.at("lambda2_min").get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(m.at("disconnected_at_s").get<double>(), 0.05);
  const std::string csv = test::readFile(dir.file("d.csv"));
  EXPECT_EQ(
      csv.rfind("t,robot,name,value\n0.0000,1,err,1\n0.0000,2,err,3\n0.0000,2,uc_norm,2\n0.0000,,lambda2_true,0.4\n",
                0),
      0U)
      << csv;
}

TEST(DiagnosticsRecorder, EstimatesOfLambda2GiveTheirRelativeErrorWhileConnected) {
  test::TempDir dir;
  nlohmann::json m;
  {
    DiagnosticsRecorder rec(dir.file("d.csv"), false);
    const std::vector<control::Diagnostic> a0{{"lambda2_estimate", 0.44}}, b0{{"lambda2_estimate", 0.3}};
    const std::vector<control::Diagnostic> a1{{"lambda2_estimate", 0.5}};
    rec.tick(0.0, 0.05, {{RobotId{1}, &a0}, {RobotId{2}, &b0}}, GroupGraph{0.4, 1, {}});
    rec.tick(0.05, 0.05, {{RobotId{1}, &a1}}, GroupGraph{0.0, 2, {}});  // disconnected: no relative error
    rec.tick(0.1, 0.05, {{RobotId{1}, &a1}}, GroupGraph{0.25, 1, {}});
    rec.addToMetrics(m);
  }
  const auto& e = m.at("diagnostics").at("lambda2_estimate_rel_error");
  EXPECT_NEAR(e.at("max").get<double>(), 1.0, 1e-12);                        // 0.5 against 0.25
  EXPECT_NEAR(e.at("min").get<double>(), 0.1, 1e-12);                        // 0.44 against 0.4
  EXPECT_NEAR(e.at("mean").get<double>(), (0.1 + 0.25 + 1.0) / 3.0, 1e-12);  // three estimates
  EXPECT_NEAR(e.at("final").get<double>(), 1.0, 1e-12);
  EXPECT_NE(test::readFile(dir.file("d.csv")).find("0.0000,2,lambda2_estimate_rel_error,0.25"), std::string::npos);
}

TEST(DiagnosticsRecorder, MinAndMaxFollowLaterValuesBelowAndAboveTheFirst) {
  test::TempDir dir;
  nlohmann::json m;
  {
    DiagnosticsRecorder rec(dir.file("d.csv"), false);
    const double values[] = {3.0, 5.0, 0.5, 2.0, 9.0, 4.0};
    for (int k = 0; k < 6; ++k) {
      const std::vector<control::Diagnostic> d{{"gap", values[k]}};
      rec.tick(0.05 * k, 0.05, {{RobotId{1}, &d}}, GroupGraph{});
    }
    rec.flush();
    rec.addToMetrics(m);
  }
  const auto& gap = m.at("diagnostics").at("gap");
  EXPECT_DOUBLE_EQ(gap.at("min").get<double>(), 0.5) << "the third value, below the first";
  EXPECT_DOUBLE_EQ(gap.at("max").get<double>(), 9.0) << "the fifth value, above the first";
  EXPECT_DOUBLE_EQ(gap.at("final").get<double>(), 4.0);
}

TEST(DiagnosticsRecorder, NothingDefinedGivesNulls) {
  test::TempDir dir;
  nlohmann::json m;
  DiagnosticsRecorder rec(dir.file("d.csv"), false);
  rec.addToMetrics(m);
  EXPECT_TRUE(m.at("lambda2_min").is_null());
  EXPECT_TRUE(m.at("disconnected_at_s").is_null());
  EXPECT_TRUE(m.at("diagnostics").empty());
}

TEST(SimulationDiagnostics, SimulateWritesDiagnosticsAndTheGraphMetrics) {
  test::TempDir dir;
  // Two robots 0.4 m apart under a 0.3 m sensing range: disconnected from the first tick; a
  // rendezvous controller reports its neighbour count (0 each).
  const Scenario s = parseScenario(R"({"duration_s": 1, "control_period_s": 0.1, "collisions": false,
      "channel": {"sensing_range_m": 0.3, "weight_threshold": 0.2},
      "defaults": {"controller": {"name": "consensus_rendezvous"}},
      "robots": [{"id": 1, "pose": [0.5, 0.5, 0]}, {"id": 2, "pose": [0.9, 0.5, 0]}]})",
                                   "t.json");
  SimulationOptions o;
  o.out_dir = dir.file("out");
  o.progress = false;
  o.plot = false;
  runSimulation(s, o);
  const auto m = nlohmann::json::parse(test::readFile(dir.file("out/metrics.json")));
  EXPECT_DOUBLE_EQ(m.at("disconnected_at_s").get<double>(), 0.0);
  EXPECT_NEAR(m.at("lambda2_min").get<double>(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.at("diagnostics").at("neighbours").at("max").get<double>(), 0.0);
  const std::string csv = test::readFile(dir.file("out/diagnostics.csv"));
  std::size_t group_rows = 0;
  for (auto at = csv.find(",,lambda2_true,"); at != std::string::npos; at = csv.find(",,lambda2_true,", at + 1)) {
    ++group_rows;
  }
  EXPECT_EQ(group_rows, 10U) << "one group row per control tick over 1 s at 10 Hz";
}

TEST(SimulationDiagnostics, AWeightThresholdOutsideTheOpenUnitIntervalIsRefused) {
  MOREPUCKS_EXPECT_THROW_WITH(parseScenario(R"({"channel": {"sensing_range_m": 0.3, "weight_threshold": 1},
      "defaults": {"controller": {"name": "stop"}}, "robots": [{"id": 1, "pose": [1, 1, 0]}]})",
                                            "t.json"),
                              ConfigError, "t.json: /channel/weight_threshold: expected a number in");
}

}  // namespace
}  // namespace morepucks::sim
