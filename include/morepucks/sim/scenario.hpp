// SPDX-License-Identifier: GPL-3.0-or-later
// Simulation scenarios (JSON). See docs/configuration.md for the format.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/control/parameters.hpp"
#include "morepucks/control/safety_filter.hpp"
#include "morepucks/log/log_format.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/model/geometry_set.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/sim/channel.hpp"
#include "morepucks/sim/proximity.hpp"
#include "morepucks/sim/robot_models.hpp"

namespace morepucks::sim {

struct NoiseConfig {
  double process_position_m_sqrt_s = 0.0;  ///< random walk added to the true position
  double process_theta_rad_sqrt_s = 0.0;
  double measurement_position_m = 0.0;  ///< standard deviation added to what controllers see
  double measurement_theta_rad = 0.0;
};

struct RobotSpec {
  RobotId id;
  std::string name;
  Pose2D initial_pose;
  ModelConfig model;
  std::string controller;
  control::ParamSet params;
  double active_from_s = 0.0;            ///< joins the world then (or as soon as its start spot is free)
  std::optional<double> active_until_s;  ///< leaves the world then; never when empty
};

/// What success means for a run of the scenario: a metric of metrics.json (dotted key, e.g.
/// "diagnostics.formation_error_m.final"), a comparison and a bound. A null or missing metric fails.
struct SuccessCriterion {
  std::string metric;
  std::string op;  ///< "<", "<=", ">", ">="
  double value = 0.0;
  /// Whether `metrics` (a metrics.json document) meets the criterion.
  bool met(const nlohmann::json& metrics) const;
};

/// Reads {"metric", "op", "value"}. @throws ConfigError
SuccessCriterion successCriterionFromJson(const JsonNode& node);
/// The criterion as successCriterionFromJson reads it back.
nlohmann::json toJson(const SuccessCriterion& criterion);

struct Scenario {  // NOLINT(bugprone-exception-escape): its implicit members allocate; only std::bad_alloc escapes
  std::string name;
  std::string description;
  std::string source;  ///< file it was read from (or a label)
  Arena arena;
  GeometrySet geometry;  ///< named curves, polygons and point sets the controllers may refer to
  double duration_s = 60.0;
  double dt_s = 0.001;             ///< physics step
  double control_period_s = 0.05;  ///< controllers run every control period
  double log_period_s = 0.05;      ///< trajectory rows are written every log period
  /// "logging": {"format": "csv" | "csv.gz"}: the trajectory, diagnostics and events logs' format
  log::LogFormat log_format = log::LogFormat::csv;
  std::uint64_t seed = 1;
  bool collisions = true;  ///< bodies and walls push robots apart
  ChannelConfig channel;
  NoiseConfig noise;
  ProximityModel proximity;                   ///< how e-pucks' IR readings are emulated ("enabled": false turns it off)
  std::optional<double> stop_spread_below_m;  ///< ends the run early once the group is this tight
  std::optional<SuccessCriterion> success;    ///< metrics.json then says "success": true/false
  control::SafetyFilterConfig safety_filter;  ///< off unless the scenario's "safety_filter" turns it on
  std::vector<RobotSpec> robots;
  nlohmann::json document;  ///< the document as read, recorded with the run
};

/// A run description's "safety_filter" block over `defaults`, checked against its robots' models.
/// @throws ConfigError naming a robot whose model the filter cannot keep safe.
control::SafetyFilterConfig readSafetyFilter(const JsonNode& node, const std::vector<RobotSpec>& robots,
                                             control::SafetyFilterConfig defaults);

/// @throws ConfigError naming the file, JSON pointer and expectation.
Scenario loadScenario(const std::string& path, std::optional<std::uint64_t> seed_override = std::nullopt);
Scenario parseScenario(const std::string& text, const std::string& source,
                       std::optional<std::uint64_t> seed_override = std::nullopt);

}  // namespace morepucks::sim
