// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/group_diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/compile.h>
#include <fmt/format.h>

#include "morepucks/control/graph.hpp"

namespace morepucks::sim {

DiagnosticsRecorder::DiagnosticsRecorder(const std::string& csv_path, bool overwrite)
    : csv_(csv_path, "t,robot,name,value", overwrite) {}

void DiagnosticsRecorder::add(double t_s, double dt_s, const std::string& robot, const std::string& name,
                              double value) {
  csv_.writeRow(fmt::format("{:.4f},{},{},{:.9g}", t_s, robot, log::csvField(name), value));
  accumulate(t_s, dt_s, robot, name, value);
}

void DiagnosticsRecorder::writeRobotRows(double t_s, const std::vector<RobotDiagnostics>& robots, WorkerPool* pool) {
  rows_.reset(pool == nullptr ? 1 : pool->threads(), csv_.compressed());
  const auto slice = [&](std::size_t k, std::size_t begin, std::size_t end) {
    auto out = fmt::appender(rows_.text(k));
    const std::string* name = nullptr;  // the last name escaped, and its field
    std::string field;
    for (std::size_t i = begin; i < end; ++i) {
      for (const auto& d : *robots[i].second) {
        if (name == nullptr || *name != d.name) {
          name = &d.name;
          field = log::csvField(d.name);
        }
        fmt::format_to(out, FMT_COMPILE("{:.4f},{},{},{:.9g}\n"), t_s, robots[i].first.value, field, d.value);
        rows_.counted(k);
      }
    }
    rows_.close(k);
  };
  if (pool == nullptr) {
    slice(0, 0, robots.size());
  } else {
    pool->forEachSlice(robots.size(), slice, 256);
  }
  rows_.writeTo(csv_);
}

void DiagnosticsRecorder::accumulate(double t_s, double dt_s, const std::string& robot, const std::string& name,
                                     double value) {
  if (!std::isfinite(value)) {
    return;  // logged as it is, kept out of the aggregates
  }
  if (name == "goal_reached" && !robot.empty()) {
    std::optional<double>& reached = goal_reached_s_.try_emplace(robot).first->second;
    if (value >= 0.5 && !reached) {
      reached = t_s;  // the first tick within the goal's tolerance
    }
  }
  Stats& s = stats_[name];
  s.max = s.count == 0 ? value : std::max(s.max, value);
  s.min = s.count == 0 ? value : std::min(s.min, value);
  s.sum += value;
  ++s.count;
  s.integral += value * dt_s;
  if (s.last_tick_t != t_s) {
    s.last_tick_t = t_s;
    s.last_tick_sum = 0.0;
    s.last_tick_count = 0;
  }
  s.last_tick_sum += value;
  ++s.last_tick_count;
  s.final = s.last_tick_sum / static_cast<double>(s.last_tick_count);
}

void DiagnosticsRecorder::tick(double t_s, double dt_s, const std::vector<RobotDiagnostics>& robots,
                               const GroupGraph& group, WorkerPool* pool) {
  writeRobotRows(t_s, robots, pool);
  const std::string none;
  for (const auto& [id, diagnostics] : robots) {
    for (const auto& d : *diagnostics) {
      // (the robot's name only where the aggregates keep it: goal_reached, by robot)
      accumulate(t_s, dt_s, d.name == "goal_reached" ? std::to_string(id.value) : none, d.name, d.value);
    }
  }
  if (group.lambda2_true) {
    estimateErrors(t_s, dt_s, robots, *group.lambda2_true);
    add(t_s, dt_s, "", "lambda2_true", *group.lambda2_true);
    lambda2_min_ = lambda2_min_ ? std::min(*lambda2_min_, *group.lambda2_true) : *group.lambda2_true;
  }
  for (const ComponentLambda2& part : group.parts) {
    add(t_s, dt_s, "", "lambda2_component", part.lambda2);  // disconnected: each component's own
  }
  if (group.components > 1 && !disconnected_at_s_) {
    disconnected_at_s_ = t_s;
  }
}

void DiagnosticsRecorder::estimateErrors(double t_s, double dt_s, const std::vector<RobotDiagnostics>& robots,
                                         double lambda2_true) {
  // A robot's lambda_2 estimate against the true value: undefined while the graph is disconnected.
  if (!(lambda2_true > 1e-9)) {
    return;
  }
  for (const auto& [id, diagnostics] : robots) {
    for (const auto& d : *diagnostics) {
      if (d.name == "lambda2_estimate" && std::isfinite(d.value)) {
        add(t_s, dt_s, std::to_string(id.value), "lambda2_estimate_rel_error",
            std::abs(d.value - lambda2_true) / lambda2_true);
      }
    }
  }
}

void DiagnosticsRecorder::effort(const control::Command& c, double dt_s) {
  using control::CommandKind;
  double magnitude = 0.0;
  switch (c.kind) {
    case CommandKind::velocity:
    case CommandKind::acceleration:
    case CommandKind::force: magnitude = norm(c.planar); break;
    case CommandKind::unicycle: magnitude = std::abs(c.v_m_s); break;
    case CommandKind::wheel_speeds: magnitude = 0.5 * (std::abs(c.left_steps_s) + std::abs(c.right_steps_s)); break;
  }
  if (std::isfinite(magnitude)) {
    effort_[control::toString(c.kind)] += magnitude * dt_s;
  }
}

void DiagnosticsRecorder::clearance(double min_clearance_m) {
  min_clearance_m_ = min_clearance_m_ ? std::min(*min_clearance_m_, min_clearance_m) : min_clearance_m;
}

std::optional<double> obstacleClearance(const Arena& arena, const std::vector<Vec2>& positions, double body_radius_m) {
  if (arena.obstacles.empty() || positions.empty()) {
    return std::nullopt;
  }
  double best = std::numeric_limits<double>::infinity();
  for (const Vec2& p : positions) {
    best = std::min(best, arena.distanceToObstacles(p) - body_radius_m);
  }
  return best;
}

void DiagnosticsRecorder::addToMetrics(nlohmann::json& metrics) const {
  nlohmann::json effort = nlohmann::json::object();
  for (const auto& [kind, value] : effort_) {
    effort[kind] = value;
  }
  metrics["control_effort"] = std::move(effort);
  metrics["min_obstacle_clearance_m"] = min_clearance_m_ ? nlohmann::json(*min_clearance_m_) : nlohmann::json(nullptr);
  metrics["lambda2_min"] = lambda2_min_ ? nlohmann::json(*lambda2_min_) : nlohmann::json(nullptr);
  metrics["disconnected_at_s"] = disconnected_at_s_ ? nlohmann::json(*disconnected_at_s_) : nlohmann::json(nullptr);
  nlohmann::json d = nlohmann::json::object();
  for (const auto& [name, s] : stats_) {
    d[name] = {{"mean", s.sum / static_cast<double>(s.count)},
               {"max", s.max},
               {"min", s.min},
               {"final", s.final},
               {"integral", s.integral}};
  }
  metrics["diagnostics"] = std::move(d);
  addFilterAndGoals(metrics);
}

void DiagnosticsRecorder::addFilterAndGoals(nlohmann::json& metrics) const {
  const auto active = stats_.find("safety_filter_active");
  if (active != stats_.end()) {
    const auto deviation = stats_.find("safety_filter_deviation_m_s");
    const auto infeasible = stats_.find("safety_filter_infeasible");
    nlohmann::json dev = {{"integral", 0.0}, {"mean", 0.0}, {"max", 0.0}};
    if (deviation != stats_.end()) {
      const Stats& s = deviation->second;
      dev = {{"integral", s.integral}, {"mean", s.sum / static_cast<double>(s.count)}, {"max", s.max}};
    }
    metrics["safety_filter"] = {{"active_fraction", active->second.sum / static_cast<double>(active->second.count)},
                                {"deviation", dev},
                                {"infeasible_count", infeasible != stats_.end() ? infeasible->second.sum : 0.0}};
  }
  if (!goal_reached_s_.empty()) {
    nlohmann::json times = nlohmann::json::object();
    std::size_t reached = 0;
    for (const auto& [robot, t] : goal_reached_s_) {
      times[robot] = t ? nlohmann::json(*t) : nlohmann::json(nullptr);
      reached += t ? 1 : 0;
    }
    double last = 0.0;
    for (const auto& [robot, t] : goal_reached_s_) {
      last = t ? std::max(last, *t) : last;
    }
    metrics["goal_reached_s"] = std::move(times);
    metrics["goals_reached_fraction"] = static_cast<double>(reached) / static_cast<double>(goal_reached_s_.size());
    metrics["goals_all_reached_s"] = reached == goal_reached_s_.size() ? nlohmann::json(last) : nlohmann::json(nullptr);
  }
}

}  // namespace morepucks::sim
