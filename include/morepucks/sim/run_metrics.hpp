// SPDX-License-Identifier: GPL-3.0-or-later
// The metrics of a simulated run as a struct, and its one writer to metrics.json (keys as
// documented in docs/outputs); the robot_times block is shared with arena runs.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/model/types.hpp"

namespace morepucks::sim {

/// When a robot joined and left the run, seconds on the run's clock (nullopt: from the start / to the end).
struct RobotTimes {
  std::optional<double> joined_s;
  std::optional<double> left_s;
};

/// metrics.json's "robot_times": {"<id>": {"joined_s": .., "left_s": ..}} (null for nullopt).
nlohmann::json toJson(const std::map<RobotId, RobotTimes>& times);

struct SimulationMetrics {
  std::string scenario;  ///< the scenario's name
  std::string source;    ///< the file it came from
  std::uint64_t seed = 0;
  double requested_duration_s = 0.0;
  double dt_s = 0.0;
  double duration_s = 0.0;  ///< simulated
  std::uint64_t steps = 0;
  std::uint64_t control_steps = 0;
  double wall_time_s = 0.0;
  double real_time_factor = 0.0;
  double min_inter_robot_distance_m = 0.0;  ///< infinity (null in JSON) with fewer than two robots
  double min_inter_robot_distance_t_s = 0.0;
  double min_controlled_point_distance_m = 0.0;  ///< ground truth, every physics step
  double initial_spread_m = 0.0;
  double final_spread_m = 0.0;
  std::size_t robots = 0;
  std::size_t halted_robots = 0;
  std::size_t events = 0;
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_delivered = 0;
  std::uint64_t messages_lost = 0;
  std::map<RobotId, RobotTimes> robot_times;
  /// The group aggregates (control_effort, lambda2_min, diagnostics, ...) as
  /// sim::DiagnosticsRecorder::addToMetrics writes them.
  nlohmann::json group = nlohmann::json::object();
  bool interrupted = false;
  bool stop_condition_met = false;
  std::optional<bool> success;  ///< the scenario's success criterion, when it has one
};

/// The whole metrics.json of a simulation.
nlohmann::json toJson(const SimulationMetrics& m);

}  // namespace morepucks::sim
