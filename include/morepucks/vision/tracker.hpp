// SPDX-License-Identifier: GPL-3.0-or-later
// Tracking: per-robot continuity over frames. Each frame, a robot is searched first in a window
// around its last image position; robots not found there are searched in one full-frame colour
// pass. A detection is accepted only if its marker validates and the jump from the last accepted
// pose is physically plausible; otherwise the robot is reported not visible (never a guess).
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "morepucks/model/snapshot.hpp"
#include "morepucks/vision/calibration.hpp"
#include "morepucks/vision/color_filter.hpp"
#include "morepucks/vision/localizer.hpp"
#include "morepucks/vision/vision_config.hpp"

namespace morepucks::vision {

/// One robot in one processed frame.
struct TrackedRobot {
  RobotId id;
  bool visible = false;
  Pose2D pose;         ///< arena frame; NaN when not visible
  Vec2 image_px{};     ///< barycentre in the image (meaningful when visible)
  cv::Rect roi_px;     ///< the region the localizer analysed this frame (empty when none was)
  std::string reason;  ///< why it is not visible ("" when visible)
};

/// Everything the tracker produced for one frame.
struct TrackResult {
  Timestamp stamp{0};
  std::uint64_t sequence = 0;
  std::vector<TrackedRobot> robots;  ///< in config order
  bool full_scan = false;            ///< a full-frame colour pass was needed
  /// When the capture thread received the frame (Frame::received; the epoch when unknown).
  std::chrono::steady_clock::time_point received{};
};

struct TrackerCounters {
  std::uint64_t frames = 0;
  std::uint64_t full_scans = 0;
  std::uint64_t rejected_jumps = 0;
  std::uint64_t rejected_markers = 0;
};

/// The filter -> localize -> track chain. Not thread-safe: one Tracker per processing thread.
class Tracker {
 public:
  /// @throws InvalidArgument for an unusable config (see Calibration, ColorClassifier).
  explicit Tracker(VisionConfig config);
  // Parts hold references to the config and classifier members: not copyable or movable.
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  /// Processes one BGR frame captured at `stamp`. @throws InvalidArgument for a frame of the wrong
  /// size or type.
  TrackResult process(const cv::Mat& bgr, Timestamp stamp);
  /// The latest state as a WorldSnapshot (velocity from the last two measurements; age since seen).
  WorldSnapshot snapshot() const;
  /// Forgets every track (next frame starts with full-frame searches).
  void reset();

  const VisionConfig& config() const { return config_; }
  const Calibration& calibration() const { return calibration_; }
  const ColorClassifier& classifier() const { return classifier_; }
  const TrackerCounters& counters() const { return counters_; }
  /// Instruction-set path of the localizer (see Localizer::setSimdPath).
  void setSimdPath(SimdPath path) { localizer_.setSimdPath(path); }
  SimdPath simdPath() const { return localizer_.simdPath(); }

 private:
  struct State {
    bool has_track = false;
    Vec2 last_px{};
    Pose2D last_pose{};
    Timestamp last_seen{0};
    Pose2D prev_pose{};
    Timestamp prev_seen{0};
    bool has_prev = false;
    int lost_frames = 0;
    bool visible = false;  ///< in the last processed frame
  };
  bool tryBlob(const cv::Mat& bgr, std::size_t i, const ColorBlob& blob, Timestamp stamp, TrackedRobot& out);

  VisionConfig config_;
  Calibration calibration_;
  ColorClassifier classifier_;
  double image_px_per_m_;  ///< at marker height
  Localizer localizer_;
  ColorScan scan_;
  std::vector<State> states_;
  Timestamp last_stamp_{0};
  std::uint64_t last_sequence_ = 0;
  std::vector<ColorBlob> blobs_;  // findBlobs' output, reused
  TrackerCounters counters_;
};

}  // namespace morepucks::vision
