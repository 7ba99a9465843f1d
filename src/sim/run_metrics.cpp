// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.json of a simulated run, from its struct.
#include "morepucks/sim/run_metrics.hpp"

#include <cmath>

namespace morepucks::sim {

namespace {

nlohmann::json finiteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json valueOrNull(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json toJson(const std::map<RobotId, RobotTimes>& times) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [id, t] : times) {
    j[std::to_string(id.value)] = {{"joined_s", valueOrNull(t.joined_s)}, {"left_s", valueOrNull(t.left_s)}};
  }
  return j;
}

nlohmann::json toJson(const SimulationMetrics& m) {
  nlohmann::json j = m.group;
  j["scenario"] = m.scenario;
  j["source"] = m.source;
  j["seed"] = m.seed;
  j["robots"] = m.robots;
  j["duration_s"] = m.duration_s;
  j["requested_duration_s"] = m.requested_duration_s;
  j["dt_s"] = m.dt_s;
  j["steps"] = m.steps;
  j["control_steps"] = m.control_steps;
  j["wall_time_s"] = m.wall_time_s;
  j["real_time_factor"] = m.real_time_factor;
  j["min_inter_robot_distance_m"] = finiteOrNull(m.min_inter_robot_distance_m);
  j["min_inter_robot_distance_t_s"] = m.min_inter_robot_distance_t_s;
  j["min_controlled_point_distance_m"] = finiteOrNull(m.min_controlled_point_distance_m);
  j["initial_spread_m"] = m.initial_spread_m;
  j["final_spread_m"] = m.final_spread_m;
  j["halted_robots"] = m.halted_robots;
  j["events"] = m.events;
  j["messages"] = {{"sent", m.messages_sent}, {"delivered", m.messages_delivered}, {"lost", m.messages_lost}};
  j["robot_times"] = toJson(m.robot_times);
  j["interrupted"] = m.interrupted;
  j["stop_condition_met"] = m.stop_condition_met;
  if (m.success) {
    j["success"] = *m.success;
  }
  return j;
}

}  // namespace morepucks::sim
