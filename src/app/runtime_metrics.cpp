// SPDX-License-Identifier: GPL-3.0-or-later
// metrics.json of an arena run, from its struct.
#include "morepucks/app/runtime_metrics.hpp"

namespace morepucks::app {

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

nlohmann::json toJson(const RuntimeMetrics& m) {
  nlohmann::json j = m.group;
  j["experiment"] = m.experiment;
  j["source"] = m.source;
  j["duration_s"] = m.duration_s;
  j["frames_captured"] = m.frames_captured;
  j["capture_error"] = m.capture_error ? nlohmann::json(*m.capture_error) : nlohmann::json(nullptr);
  j["dropped_frames"] = m.dropped_frames;
  if (m.processing) {
    j["frames_processed"] = m.processing->frames;
    j["processing_ms_mean"] = m.processing->ms_mean;
    j["processing_ms_max"] = m.processing->ms_max;
    j["processing_error"] = m.processing->error;
  }
  j["control_steps"] = m.control_steps;
  j["safety_stops"] = m.safety_stops;
  j["events"] = m.events;
  j["robot_times"] = sim::toJson(m.robot_times);
  j["latency"] = {{"capture_to_processed", toJson(m.capture_to_processed)},
                  {"capture_to_commanded", toJson(m.capture_to_commanded)},
                  {"capture_to_written", toJson(m.capture_to_written)}};
  if (m.tracking_vs_truth) {
    j["tracking_vs_truth"] = {{"position_error", toJson(m.tracking_vs_truth->first, "mm")},
                              {"heading_error", toJson(m.tracking_vs_truth->second, "deg")}};
  }
  nlohmann::json links = nlohmann::json::object();
  for (const auto& [id, l] : m.links) {
    links[std::to_string(id.value)] = toJson(l);
  }
  j["links"] = std::move(links);
  return j;
}

}  // namespace morepucks::app
