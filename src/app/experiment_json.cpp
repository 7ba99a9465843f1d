// SPDX-License-Identifier: GPL-3.0-or-later
// Writing experiments: the one serialiser of the typed app::Experiment to the experiment-file JSON
// (docs/experiments.md) that parseExperiment reads back to an equal experiment.
#include <fmt/format.h>

#include "morepucks/app/experiment.hpp"
#include "morepucks/log/atomic_file.hpp"

namespace morepucks::app {

namespace {

template <class T>
void putOptional(nlohmann::json& j, const char* key, const std::optional<T>& value) {
  if (value) {
    j[key] = *value;
  }
}

nlohmann::json sourceToJson(const Experiment& e) {
  switch (e.source) {
    case SourceKind::simulated: break;
    case SourceKind::camera: {
      const vision::CameraSettings& c = e.camera;
      nlohmann::json j = {{"type", "camera"},         {"device", c.device}, {"width_px", c.width_px},
                          {"height_px", c.height_px}, {"fps", c.fps},       {"fourcc", c.fourcc}};
      putOptional(j, "auto_exposure", c.auto_exposure);
      putOptional(j, "exposure", c.exposure);
      putOptional(j, "gain", c.gain);
      putOptional(j, "auto_white_balance", c.auto_white_balance);
      putOptional(j, "white_balance_k", c.white_balance_k);
      return j;
    }
    case SourceKind::video:
      return {{"type", "video"},
              {"path", e.video_path},
              {"pacing", e.video_pacing == vision::Pacing::as_fast_as_possible ? "fast" : "realtime"}};
  }
  return {{"type", "simulated"}};
}

}  // namespace

nlohmann::json robotToJson(const ExperimentRobot& r) {
  nlohmann::json j = {{"id", r.id.value},
                      {"name", r.name},
                      {"port", r.port},
                      {"controller", {{"name", r.controller}, {"params", r.params.toJson()}}},
                      {"lookahead_m", r.model.lookahead_m},
                      {"wheel_diameter_m", r.model.epuck.wheel_diameter_m},
                      {"axle_length_m", r.model.epuck.axle_m},
                      {"widgets", nlohmann::json::array()}};
  for (const WidgetKind w : r.widgets) {
    j["widgets"].push_back(toString(w));
  }
  if (r.initial_pose) {
    j["initial_pose"] = {r.initial_pose->x_m, r.initial_pose->y_m, r.initial_pose->theta_rad};
  }
  if (!r.adapter.empty()) {
    j["adapter"] = r.adapter;
  }
  if (r.port == "emulated") {
    j["firmware"] = r.firmware;
    j["radio"] = r.radio;
  }
  return j;
}

nlohmann::json experimentToJson(const Experiment& e) {
  nlohmann::json doc = {
      {"name", e.name},
      {"source", sourceToJson(e)},
      {"vision", vision::visionConfigToJson(e.vision)},
      {"control", {{"rate_hz", e.control_rate_hz}}},
      {"channel", sim::channelConfigToJson(e.channel)},
      {"safety",
       {{"max_pose_age_s", e.safety.max_pose_age_s},
        {"arena_margin_m", e.safety.arena_margin_m},
        {"max_position_std_m", e.safety.max_position_std_m},
        {"stop_on_degraded_link", e.safety.stop_on_degraded_link}}},
      {"duration_s", e.duration_s},
      {"record", {{"video", e.record.video}, {"video_overlay", e.record.video_overlay}}},
      {"simulation",
       {{"seed", e.simulation.seed},
        {"latency_ms", e.simulation.latency_ms},
        {"jitter_ms", e.simulation.jitter_ms},
        {"noise_sigma", e.simulation.noise_sigma},
        {"wheel_diameter_error", e.simulation.wheel_diameter_error},
        {"wheel_error", e.simulation.wheel_error},
        {"collisions", e.simulation.collisions},
        {"occlusions", nlohmann::json::array()},
        {"camera_stalls", nlohmann::json::array()},
        {"reply_loss_probability", e.simulation.reply_loss_probability}}},
      {"pose_source", toString(e.pose_source)},
  };
  for (const Occlusion& o : e.simulation.occlusions) {
    doc["simulation"]["occlusions"].push_back({{"t_s", o.t_s},
                                               {"duration_s", o.duration_s},
                                               {"region_m", {o.center_m.x, o.center_m.y, o.radii_m.x, o.radii_m.y}}});
  }
  for (const CameraStall& c : e.simulation.camera_stalls) {
    doc["simulation"]["camera_stalls"].push_back({{"t_s", c.t_s}, {"duration_s", c.duration_s}});
  }
  if (!e.description.empty()) {
    doc["description"] = e.description;
  }
  if (!e.geometry.empty()) {
    doc["geometry"] = geometrySetToJson(e.geometry);
  }
  if (!e.plugins.empty()) {
    doc["plugins"] = e.plugins;
  }
  if (e.success) {
    doc["success"] = sim::toJson(*e.success);
  }
  doc["safety_filter"] = control::toJson(e.safety_filter);
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& r : e.robots) {
    robots.push_back(robotToJson(r));
  }
  doc["robots"] = robots;
  return doc;
}

void saveExperiment(const Experiment& e, const std::string& path) {
  log::writeFileAtomically(path, experimentToJson(e).dump(2) + "\n");
}

}  // namespace morepucks::app
