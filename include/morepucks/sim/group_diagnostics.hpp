// SPDX-License-Identifier: GPL-3.0-or-later
// What a run records about its control ticks beyond the poses: every diagnostic the controllers
// report and the group's graph (thesis chapter 4: the true weighted lambda_2, connectivity), as
// diagnostics.csv rows and as the aggregates of metrics.json.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/control/controller.hpp"
#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/row_slices.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/model/types.hpp"
#include "morepucks/sim/channel.hpp"
#include "morepucks/sim/group_graph.hpp"

namespace morepucks::sim {

/// Writes diagnostics.csv (`t,robot,name,value`; group values with an empty robot) and keeps, per
/// diagnostic name, its mean over robots and ticks, maximum, minimum, final value (mean over the robots
/// that reported it at its last tick) and time integral summed over robots.
class DiagnosticsRecorder {
 public:
  /// @throws IoError when the file cannot be created.
  DiagnosticsRecorder(const std::string& csv_path, bool overwrite);

  using RobotDiagnostics = std::pair<RobotId, const std::vector<control::Diagnostic>*>;
  /// One control tick at t_s, period dt_s (the integral's step). With the true lambda_2 > 0, every
  /// robot's "lambda2_estimate" also gives "lambda2_estimate_rel_error" (|estimate - true| / true).
  /// With a pool, the robots' rows are formatted (and compressed) on its threads: the same file.
  void tick(double t_s, double dt_s, const std::vector<RobotDiagnostics>& robots, const GroupGraph& group,
            WorkerPool* pool = nullptr);
  /// Adds one robot's command over one control period to the control effort: the integral of the
  /// command's norm per kind (velocity, acceleration, force: |planar|; unicycle: |v|; wheel_speeds:
  /// the mean of |left| and |right|, steps/s).
  void effort(const control::Command& command, double dt_s);
  /// Records the smallest clearance (body surface to obstacle surface) of the group at a tick.
  void clearance(double min_clearance_m);
  void flush() { csv_.flush(); }

  /// Adds "lambda2_min" (null if never defined), "disconnected_at_s" (first tick with more than one
  /// component; null if never), "control_effort": {kind: integral}, "min_obstacle_clearance_m" (null
  /// if never recorded) and "diagnostics": {name: {mean, max, min, final, integral}} to `metrics`.
  /// With a safety filter: "safety_filter": {"active_fraction" (robot-ticks it changed the command),
  /// "deviation": {integral, mean, max} of |u - u_nominal| (m/s; integral in m), "infeasible_count"
  /// (robot-ticks without a feasible command)}. With go_to_goal robots: "goal_reached_s" {robot:
  /// first tick within the goal's tolerance, null if never}, "goals_reached_fraction" and
  /// "goals_all_reached_s" (when the last one got there; null unless all did).
  void addToMetrics(nlohmann::json& metrics) const;

 private:
  struct Stats {
    double sum = 0.0;
    std::size_t count = 0;
    double max = 0.0;
    double min = 0.0;
    double integral = 0.0;
    double final = 0.0;
    double last_tick_t = -1.0;
    double last_tick_sum = 0.0;
    std::size_t last_tick_count = 0;
  };
  void add(double t_s, double dt_s, const std::string& robot, const std::string& name, double value);
  /// The aggregates' part of add(), without the row.
  void accumulate(double t_s, double dt_s, const std::string& robot, const std::string& name, double value);
  /// The robots' rows of one tick (add()'s, in the same order), in slices on `pool` when given.
  void writeRobotRows(double t_s, const std::vector<RobotDiagnostics>& robots, WorkerPool* pool);
  void addFilterAndGoals(nlohmann::json& metrics) const;
  /// lambda2_estimate_rel_error = |lambda2_estimate - lambda2_true| / lambda2_true for every robot
  /// that reports an estimate, while the graph is connected.
  void estimateErrors(double t_s, double dt_s, const std::vector<RobotDiagnostics>& robots, double lambda2_true);

  log::CsvWriter csv_;
  log::RowSlices rows_;
  std::map<std::string, Stats> stats_;
  std::optional<double> lambda2_min_;
  std::optional<double> disconnected_at_s_;
  std::map<std::string, double> effort_;
  std::optional<double> min_clearance_m_;
  std::map<std::string, std::optional<double>> goal_reached_s_;  ///< by robot, of those reporting goal_reached
};

/// Smallest clearance between the bodies at `positions` (radius body_radius_m) and the arena's
/// obstacles; nullopt without obstacles or robots.
std::optional<double> obstacleClearance(const Arena& arena, const std::vector<Vec2>& positions, double body_radius_m);

}  // namespace morepucks::sim
