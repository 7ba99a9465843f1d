// SPDX-License-Identifier: GPL-3.0-or-later
// The metrics of an arena run (camera, video or simulated arena) as a struct, and its one writer
// to metrics.json.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/app/latency.hpp"
#include "morepucks/model/types.hpp"
#include "morepucks/sim/run_metrics.hpp"

namespace morepucks::app {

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

/// The processing runners' frames and time per frame (over every tracker of the run).
struct ProcessingMetrics {
  std::uint64_t frames = 0;
  double ms_mean = 0.0;
  double ms_max = 0.0;
  std::string error;
};

struct RuntimeMetrics {
  std::string experiment;
  std::string source;  ///< "simulated", "camera" or "video"
  double duration_s = 0.0;
  std::uint64_t frames_captured = 0;
  std::optional<std::string> capture_error;
  std::uint64_t dropped_frames = 0;
  std::optional<ProcessingMetrics> processing;  ///< once started
  std::uint64_t control_steps = 0;
  std::size_t safety_stops = 0;
  std::size_t events = 0;
  std::map<RobotId, sim::RobotTimes> robot_times;
  SampleSummary capture_to_processed;  ///< ms
  SampleSummary capture_to_commanded;  ///< ms
  SampleSummary capture_to_written;    ///< ms
  /// Simulated arena only: tracked vs true position (mm) and heading (deg).
  std::optional<std::pair<SampleSummary, SampleSummary>> tracking_vs_truth;
  std::map<RobotId, LinkMetrics> links;
  /// The group aggregates as sim::DiagnosticsRecorder::addToMetrics writes them.
  nlohmann::json group = nlohmann::json::object();
};

/// One link's entry of metrics.json's "links".
nlohmann::json toJson(const LinkMetrics& l);
/// The whole metrics.json of an arena run.
nlohmann::json toJson(const RuntimeMetrics& m);

}  // namespace morepucks::app
