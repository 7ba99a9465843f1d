// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.json of any run, from its struct: the common keys, then the simulator's or the arena's.
#include "morepucks/log/run_metrics.hpp"

#include <cmath>

#include "morepucks/model/error.hpp"

namespace morepucks::log {

namespace {

nlohmann::json finiteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json valueOrNull(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

void addSimulator(const SimulatorMetrics& s, nlohmann::json& j) {
  j["seed"] = s.seed;
  j["robots"] = s.robots;
  j["requested_duration_s"] = s.requested_duration_s;
  j["dt_s"] = s.dt_s;
  j["steps"] = s.steps;
  j["wall_time_s"] = s.wall_time_s;
  j["real_time_factor"] = s.real_time_factor;
  j["min_inter_robot_distance_m"] = finiteOrNull(s.min_inter_robot_distance_m);
  j["min_inter_robot_distance_t_s"] = s.min_inter_robot_distance_t_s;
  j["min_controlled_point_distance_m"] = finiteOrNull(s.min_controlled_point_distance_m);
  j["initial_spread_m"] = s.initial_spread_m;
  j["final_spread_m"] = s.final_spread_m;
  j["halted_robots"] = s.halted_robots;
  j["messages"] = {{"sent", s.messages_sent}, {"delivered", s.messages_delivered}, {"lost", s.messages_lost}};
  j["interrupted"] = s.interrupted;
  j["stop_condition_met"] = s.stop_condition_met;
}

nlohmann::json errorsToJson(const std::optional<std::pair<SampleSummary, SampleSummary>>& e) {
  if (!e) {
    return nullptr;
  }
  return {{"position_error", toJson(e->first, "mm")}, {"heading_error", toJson(e->second, "deg")}};
}

nlohmann::json toJson(const OdometryMetrics& o) {
  nlohmann::json robots = nlohmann::json::object();
  for (const auto& [id, r] : o.robots) {
    robots[std::to_string(id.value)] = {{"left_wheel_scale", r.left_wheel_scale},
                                        {"right_wheel_scale", r.right_wheel_scale},
                                        {"wheel_slips", r.wheel_slips}};
    if (r.true_wheel_scales) {
      robots[std::to_string(id.value)]["true_left_wheel_scale"] = r.true_wheel_scales->first;
      robots[std::to_string(id.value)]["true_right_wheel_scale"] = r.true_wheel_scales->second;
    }
  }
  return {{"pose_source", o.pose_source},
          {"counter_samples", o.counter_samples},
          {"counter_samples_dropped", o.counter_samples_dropped},
          {"fusion", toJson(o.fusion_ms)},
          {"fused_vs_truth", errorsToJson(o.fused_vs_truth)},
          {"predicted_vs_truth", errorsToJson(o.predicted_vs_truth)},
          {"robots", std::move(robots)}};
}

void addArena(const ArenaMetrics& a, nlohmann::json& j) {
  j["frames_captured"] = a.frames_captured;
  j["capture_fps"] = a.capture_fps;
  j["capture_error"] = a.capture_error ? nlohmann::json(*a.capture_error) : nlohmann::json(nullptr);
  j["dropped_frames"] = a.dropped_frames;
  if (a.processing) {
    j["frames_processed"] = a.processing->frames;
    j["processing_ms_mean"] = a.processing->ms_mean;
    j["processing_ms_max"] = a.processing->ms_max;
    j["processing_error"] = a.processing->error;
  }
  j["safety_stops"] = a.safety_stops;
  j["latency"] = {{"capture_to_processed", toJson(a.capture_to_processed)},
                  {"capture_to_commanded", toJson(a.capture_to_commanded)},
                  {"capture_to_written", toJson(a.capture_to_written)}};
  if (a.min_inter_robot_distance_m) {
    j["min_inter_robot_distance_m"] = finiteOrNull(*a.min_inter_robot_distance_m);
  }
  if (a.tracking_vs_truth) {
    j["tracking_vs_truth"] = {{"position_error", toJson(a.tracking_vs_truth->first, "mm")},
                              {"heading_error", toJson(a.tracking_vs_truth->second, "deg")}};
  }
  j["odometry"] = toJson(a.odometry);
  nlohmann::json links = nlohmann::json::object();
  for (const auto& [id, l] : a.links) {
    links[std::to_string(id.value)] = toJson(l);
  }
  j["links"] = std::move(links);
}

}  // namespace

nlohmann::json toJson(const std::map<RobotId, RobotTimes>& times) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [id, t] : times) {
    j[std::to_string(id.value)] = {{"joined_s", valueOrNull(t.joined_s)}, {"left_s", valueOrNull(t.left_s)}};
  }
  return j;
}

nlohmann::json toJson(const SampleSummary& s, const std::string& unit) {
  return {{"count", s.count},     {"mean_" + unit, s.mean}, {"min_" + unit, s.min},
          {"p50_" + unit, s.p50}, {"p99_" + unit, s.p99},   {"max_" + unit, s.max}};
}

nlohmann::json toJson(const LinkMetrics& l) {
  nlohmann::json j = {{"state", l.state},
                      {"firmware", l.firmware},
                      {"requests", l.requests},
                      {"replies", l.replies},
                      {"timeouts", l.timeouts},
                      {"motor_writes", l.motor_writes},
                      {"rtt_mean_ms", l.rtt_mean_ms},
                      {"rtt_p99_ms", l.rtt_p99_ms},
                      {"motor_watchdog_ms", l.motor_watchdog_ms},
                      {"speed_resends", l.speed_resends},
                      {"unconfirmed_s", l.unconfirmed_s},
                      {"wheels", l.wheels},
                      {"stop_unconfirmed", l.stop_unconfirmed},
                      {"last_error", l.last_error}};
  if (l.battery) {
    j["battery"] = *l.battery;
  }
  return j;
}

nlohmann::json toJson(const RunMetrics& m) {
  if (m.simulator.has_value() == m.arena.has_value()) {
    throw InvalidArgument("run metrics need exactly one runner part (simulator or arena)");
  }
  nlohmann::json j = m.group;
  j[m.simulator ? "scenario" : "experiment"] = m.name;
  j["source"] = m.source;
  j["duration_s"] = m.duration_s;
  j["control_steps"] = m.control_steps;
  j["events"] = m.events;
  j["robot_times"] = toJson(m.robot_times);
  if (m.success) {
    j["success"] = *m.success;
  }
  if (m.simulator) {
    addSimulator(*m.simulator, j);
  } else {
    addArena(*m.arena, j);
  }
  return j;
}

}  // namespace morepucks::log
