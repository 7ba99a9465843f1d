// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/track_video.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/progress.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/vision/frame_source.hpp"
#include "morepucks/vision/tracker.hpp"

namespace morepucks::vision {

namespace {
using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// Removes the temporary file unless released.
struct PartialFile {
  std::string path;
  bool keep = false;
  ~PartialFile() {
    if (!keep && !path.empty()) {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  }
};
}  // namespace

std::string statsToJson(const TrackVideoStats& s) {
  nlohmann::ordered_json j;
  j["frames"] = s.frames;
  j["processing_ms_mean"] = s.processing_ms_mean;
  j["processing_ms_p99"] = s.processing_ms_p99;
  j["processing_ms_max"] = s.processing_ms_max;
  j["decode_ms_mean"] = s.decode_ms_mean;
  j["dropped_frames"] = s.dropped_frames;
  j["robot_frames"] = s.robot_frames;
  j["visible_robot_frames"] = s.visible_robot_frames;
  j["full_scans"] = s.full_scans;
  j["rejected_jumps"] = s.rejected_jumps;
  j["flips_corrected"] = s.flips_corrected;
  j["events"] = s.events;
  j["not_visible"] = s.not_visible;
  j["wall_time_s"] = s.wall_time_s;
  j["interrupted"] = s.interrupted;
  if (s.has_accuracy) {
    const TrackAccuracy& a = s.accuracy;
    nlohmann::ordered_json acc;
    acc["truth_visible"] = a.truth_visible;
    acc["detected"] = a.detected;
    acc["detection_rate"] = a.detectionRate();
    acc["false_positives"] = a.false_positives;
    acc["position_rmse_mm"] = 1000.0 * a.position_rmse_m;
    acc["heading_rmse_deg"] = a.heading_rmse_rad * 180.0 / 3.14159265358979323846;
    acc["heading_p95_deg"] = a.heading_p95_rad * 180.0 / 3.14159265358979323846;
    acc["heading_max_deg"] = a.heading_max_rad * 180.0 / 3.14159265358979323846;
    nlohmann::ordered_json per_robot = nlohmann::ordered_json::object();
    for (const auto& [id, r] : a.per_robot) {
      per_robot[std::to_string(id)] = {
          {"truth_visible", r.truth_visible}, {"detected", r.detected}, {"false_positives", r.false_positives}};
    }
    acc["per_robot"] = per_robot;
    j["accuracy"] = acc;
  }
  return j.dump(2) + "\n";
}

TrackVideoStats trackVideo(const TrackVideoOptions& o) {
  const auto wall0 = Clock::now();
  // Validate everything before creating any output.
  VisionConfig config = loadVisionConfig(o.config_path);
  VideoFileSource source(o.video_path);
  const SourceInfo info = source.info();
  checkFrameSize(config, info.width_px, info.height_px);
  if (o.out_csv.empty()) throw InvalidArgument("no output CSV path given");
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const auto* p : {&o.out_csv, &o.stats_json}) {
    if (!p->empty() && !o.overwrite && fs::exists(*p, ec)) {
      throw IoError(fmt::format("\"{}\" exists; refusing to replace it (use --force)", *p));
    }
  }
  Tracker tracker(std::move(config));
  const VisionConfig& cfg = tracker.config();

  PartialFile partial{o.out_csv + ".partial"};
  TrackVideoStats stats;
  std::vector<double> times_ms;
  double decode_ms = 0;
  {
    log::CsvWriter csv(partial.path, "frame,t,robot,x_m,y_m,theta_rad,visible", true);
    std::unique_ptr<log::ProgressBar> bar;
    if (o.progress) bar = std::make_unique<log::ProgressBar>("track");
    Frame frame;
    while (true) {
      if (o.interrupt != nullptr && o.interrupt->load()) {
        stats.interrupted = true;
        break;
      }
      const auto d0 = Clock::now();
      if (!source.read(frame)) break;
      decode_ms += msSince(d0);
      if (frame.image.cols != cfg.camera.width_px || frame.image.rows != cfg.camera.height_px) {
        throw IoError(fmt::format("frame {} of \"{}\" is {}x{} px, unlike the first frame", frame.index, o.video_path,
                                  frame.image.cols, frame.image.rows));
      }
      const auto t0 = Clock::now();
      const TrackResult r = tracker.process(frame.image, frame.stamp);
      times_ms.push_back(msSince(t0));
      const double t = toSeconds(frame.stamp);
      stats.events += r.events.size();
      if (o.progress) {
        for (const auto& e : r.events) {
          fmt::print(stderr, "\nframe {}: {}: {}\n", frame.index, toString(e.kind), e.message);
        }
      }
      for (const auto& robot : r.robots) {
        ++stats.robot_frames;
        if (robot.visible) {
          ++stats.visible_robot_frames;
          csv.writeRow(fmt::format("{},{:.6f},{},{:.6f},{:.6f},{:.6f},1", frame.index, t, robot.id.value,
                                   robot.pose.x_m, robot.pose.y_m, robot.pose.theta_rad));
        } else {
          ++stats.not_visible[fmt::format("{}: {}", robot.id.value, robot.reason)];
          csv.writeRow(fmt::format("{},{:.6f},{},,,,0", frame.index, t, robot.id.value));
        }
      }
      ++stats.frames;
      if (bar && info.frame_count > 0) {
        bar->update(static_cast<double>(stats.frames) / static_cast<double>(info.frame_count),
                    fmt::format("frame {}", stats.frames));
      }
    }
    if (bar) bar->finish(fmt::format("{} frames", stats.frames));
    csv.sync();
  }
  if (!stats.interrupted && source.truncated()) {
    throw IoError(source.endProblem());
  }
  if (stats.frames == 0) throw IoError(fmt::format("video \"{}\" delivered no frames", o.video_path));

  if (!times_ms.empty()) {
    double sum = 0;
    for (double v : times_ms) sum += v;
    stats.processing_ms_mean = sum / static_cast<double>(times_ms.size());
    std::vector<double> sorted = times_ms;
    std::sort(sorted.begin(), sorted.end());
    const auto idx = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(sorted.size()))) - 1;
    stats.processing_ms_p99 = sorted[std::min(idx, sorted.size() - 1)];
    stats.processing_ms_max = sorted.back();
    stats.decode_ms_mean = decode_ms / static_cast<double>(times_ms.size());
  }
  stats.full_scans = tracker.counters().full_scans;
  stats.rejected_jumps = tracker.counters().rejected_jumps;
  stats.flips_corrected = tracker.counters().flips_corrected;
  stats.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  if (stats.interrupted) {
    partial.keep = true;  // left under its .partial name: visibly incomplete
    return stats;
  }
  fs::rename(partial.path, o.out_csv, ec);
  if (ec) throw IoError(fmt::format("cannot rename \"{}\" to \"{}\": {}", partial.path, o.out_csv, ec.message()));
  partial.path.clear();
  if (!o.truth_csv.empty()) {
    stats.accuracy = compareTrackCsv(o.truth_csv, o.out_csv);
    stats.has_accuracy = true;
  }
  if (!o.stats_json.empty()) log::writeFileAtomically(o.stats_json, statsToJson(stats));
  return stats;
}

}  // namespace morepucks::vision
