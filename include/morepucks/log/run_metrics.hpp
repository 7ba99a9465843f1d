// SPDX-License-Identifier: GPL-3.0-or-later
// The metrics of any run as one struct, and its one writer to metrics.json (keys as documented in
// docs/outputs.md): what every run measures, plus what only the simulator or only an arena run
// (camera, video or simulated arena) measures.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "morepucks/model/types.hpp"

namespace morepucks::log {

/// When a robot joined and left the run, seconds on the run's clock (nullopt: from the start / to the end).
struct RobotTimes {
  std::optional<double> joined_s;
  std::optional<double> left_s;
};

/// metrics.json's "robot_times": {"<id>": {"joined_s": .., "left_s": ..}} (null for nullopt).
nlohmann::json toJson(const std::map<RobotId, RobotTimes>& times);

/// What a set of samples looks like (zeros when empty).
struct SampleSummary {
  std::size_t count = 0;  ///< every sample added, also those no longer kept
  double mean = 0.0;
  double min = 0.0;
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};

/// {count, mean_<unit>, min_<unit>, p50_<unit>, p99_<unit>, max_<unit>}.
nlohmann::json toJson(const SampleSummary& s, const std::string& unit = "ms");

/// One robot link's counters and state.
struct LinkMetrics {
  std::string state;     ///< comm::toString(LinkState)
  std::string firmware;  ///< the robot's V reply ("Version 2.0 January 2018 GCtronic"), "" before it came
  std::uint64_t requests = 0;
  std::uint64_t replies = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t motor_writes = 0;
  double rtt_mean_ms = 0.0;
  double rtt_p99_ms = 0.0;
  int motor_watchdog_ms = 0;
  std::uint64_t speed_resends = 0;  ///< speeds sent again because the robot reported another one
  double unconfirmed_s = 0.0;       ///< time the robot had not confirmed the commanded speed
  /// The wheels as the robot confirmed them: "L R" (confirmed, current), "unconfirmed (last L R)",
  /// "unknown" before the first report.
  std::string wheels;
  /// The robot's last stop was not confirmed in time (it may still be moving); cleared by a
  /// confirmation or a new drive command.
  bool stop_unconfirmed = false;
  std::string last_error;
  std::optional<std::string> battery;  ///< the last battery reply ("3650 (87%)"), when one came
};

/// One link's entry of metrics.json's "links".
nlohmann::json toJson(const LinkMetrics& l);

/// The processing runners' frames and time per frame (over every tracker of the run).
struct ProcessingMetrics {
  std::uint64_t frames = 0;
  double ms_mean = 0.0;
  double ms_max = 0.0;
  std::string error;
};

/// What only the simulator measures (ground truth at every physics step).
struct SimulatorMetrics {
  std::uint64_t seed = 0;
  double requested_duration_s = 0.0;
  double dt_s = 0.0;
  std::uint64_t steps = 0;
  double wall_time_s = 0.0;
  double real_time_factor = 0.0;
  double min_inter_robot_distance_m = 0.0;  ///< infinity (null in JSON) with fewer than two robots
  double min_inter_robot_distance_t_s = 0.0;
  double min_controlled_point_distance_m = 0.0;  ///< ground truth, every physics step
  double initial_spread_m = 0.0;
  double final_spread_m = 0.0;
  std::size_t robots = 0;
  std::size_t halted_robots = 0;
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_delivered = 0;
  std::uint64_t messages_lost = 0;
  bool interrupted = false;
  bool stop_condition_met = false;
};

/// What only an arena run measures: the camera, the tracker, the links, the latencies.
/// One robot's odometry as the estimator saw it.
struct RobotOdometryMetrics {
  double left_wheel_scale = 1.0;  ///< the estimator's online scale factors (1: the configured wheel)
  double right_wheel_scale = 1.0;
  std::size_t wheel_slips = 0;
  /// Simulated arena: the wheels' true scale factors (left, right).
  std::optional<std::pair<double, double>> true_wheel_scales;
};

/// The pose sources of an arena run (docs/experiments.md, "Pose sources").
struct OdometryMetrics {
  std::string pose_source;            ///< "camera" or "fused"
  std::uint64_t counter_samples = 0;  ///< step-counter readings received (odometry.csv rows)
  std::uint64_t counter_samples_dropped = 0;
  SampleSummary fusion_ms;  ///< compute of the pose fusion per processed frame (both pose sources)
  /// Simulated arena only: the estimator's poses against the truth, position (mm) and heading
  /// (deg), while the camera sees the robot (fused) and while it does not (predicted).
  std::optional<std::pair<SampleSummary, SampleSummary>> fused_vs_truth;
  std::optional<std::pair<SampleSummary, SampleSummary>> predicted_vs_truth;
  std::map<RobotId, RobotOdometryMetrics> robots;
};

struct ArenaMetrics {
  std::uint64_t frames_captured = 0;
  /// Frames per second over the last second of capture (0 before two frames came).
  double capture_fps = 0.0;
  std::optional<std::string> capture_error;
  std::uint64_t dropped_frames = 0;
  std::optional<ProcessingMetrics> processing;  ///< once started
  std::size_t safety_stops = 0;
  SampleSummary capture_to_processed;  ///< ms
  SampleSummary capture_to_commanded;  ///< ms
  SampleSummary capture_to_written;    ///< ms
  /// Simulated arena only: tracked vs true position (mm) and heading (deg).
  std::optional<std::pair<SampleSummary, SampleSummary>> tracking_vs_truth;
  /// Simulated arena only: the closest two robots' true centres came, over the rendered frames
  /// (infinity, null in JSON, before two robots shared a frame).
  std::optional<double> min_inter_robot_distance_m;
  OdometryMetrics odometry;
  std::map<RobotId, LinkMetrics> links;
};

/// The metrics of one run. Exactly one of `simulator` and `arena` is set: the runner that ran it.
struct RunMetrics {
  std::string name;         ///< the run description's name (metrics.json: "scenario" or "experiment")
  std::string source;       ///< simulator: the file it came from; arena: "simulated", "camera" or "video"
  double duration_s = 0.0;  ///< on the run's clock
  std::uint64_t control_steps = 0;
  std::size_t events = 0;
  std::map<RobotId, RobotTimes> robot_times;
  /// The group aggregates (control_effort, lambda2_min, diagnostics, ...) as
  /// sim::DiagnosticsRecorder::addToMetrics writes them.
  nlohmann::json group = nlohmann::json::object();
  std::optional<bool> success;  ///< the run description's success criterion, when it has one
  std::optional<SimulatorMetrics> simulator;
  std::optional<ArenaMetrics> arena;
};

/// The whole metrics.json of a run. @throws InvalidArgument when neither or both runner parts are set.
nlohmann::json toJson(const RunMetrics& m);

}  // namespace morepucks::log
