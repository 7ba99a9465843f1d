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

#include "morepucks/model/event.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/vision/calibration.hpp"
#include "morepucks/vision/color_classifier.hpp"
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
  /// Its lighting gain after this frame (Tracker::lightingGain) and the adapted colour it is looked
  /// up as (Tracker::adaptedColor), for the operator's view.
  double lighting_gain = 1.0;
  Rgb adapted_colour{};
  bool lost = false;     ///< unseen for longer than tracking.lost_event_s (robot_lost was raised)
  bool drifted = false;  ///< its gain is outside the drift limit (colour_drift was raised)
};

/// Tracking raises (model/event.hpp, flowing to the run's events.csv) robot_lost (unseen for longer
/// than tracking.lost_event_s: recalibrate or check the marker), robot_reacquired (seen again after
/// robot_lost), colour_drift (the robot's lighting gain left [1/(1+drift_limit), 1+drift_limit] of
/// its calibrated colour) and colour_drift_cleared.
/// Everything the tracker produced for one frame.
struct TrackResult {
  Timestamp stamp{0};
  std::uint64_t sequence = 0;
  std::vector<TrackedRobot> robots;  ///< in config order
  bool full_scan = false;            ///< a full-frame colour pass was needed
  std::vector<Event> events;         ///< raised while processing this frame
  /// When the capture thread received the frame (Frame::received; the epoch when unknown).
  std::chrono::steady_clock::time_point received{};
};

struct TrackerCounters {
  std::uint64_t frames = 0;
  std::uint64_t full_scans = 0;
  std::uint64_t rejected_jumps = 0;
  std::uint64_t rejected_markers = 0;
  std::uint64_t flips_corrected = 0;  ///< headings turned by pi to agree with the previous frames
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
  /// Robot `index`'s current lighting gain (its measured marker colour / its calibrated colour,
  /// smoothed; 1 before it is first seen): what the adapted colour is, gain times the calibrated mean.
  double lightingGain(std::size_t index) const { return states_[index].gain; }
  /// The adapted colour of robot `index` (its calibrated mean times its lighting gain, clipped at 255).
  Rgb adaptedColor(std::size_t index) const;
  /// Robot `index`'s lighting map (what its colour is looked up under).
  const LightingMap& lighting(std::size_t index) const { return states_[index].lighting; }
  /// The global lighting gain (median of the robots seen in the last frame).
  double globalGain() const { return global_gain_; }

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
    bool visible = false;        ///< in the last processed frame
    double gain = 1.0;           ///< lighting gain of its colour (adapted from its measured marker colour)
    LightingMap lighting;        ///< for that gain
    double heading_rad = 0;      ///< arena heading of the last accepted measurement
    int sign_disagreements = 0;  ///< consecutive measurements whose heading was flipped by ~pi
    bool lost_reported = false;
    bool drift_reported = false;
  };
  bool tryBlob(const cv::Mat& bgr, std::size_t i, const ColorBlob& blob, Timestamp stamp, TrackedRobot& out);
  cv::Rect localizerBounds(std::size_t i, const ColorBlob& blob, const cv::Mat& bgr, TrackedRobot& out) const;
  bool trackLocally(const cv::Mat& bgr, std::size_t i, Timestamp stamp, TrackedRobot& out);
  void searchFullFrame(const cv::Mat& bgr, Timestamp stamp, std::vector<bool>& pending, TrackResult& result);
  double continuousHeading(State& s, double theta, Timestamp stamp);
  void adaptLighting(std::size_t i, Timestamp stamp, TrackResult& result);
  void updateGlobalLighting(const TrackResult& result);
  void reportLost(Timestamp stamp, TrackResult& result);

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
  double side_px_ = 0;           ///< marker side in the image
  double expected_samples_ = 0;  ///< colour samples of a whole marker on the scan lattice
  int min_samples_ = 3;
  double global_gain_ = 1.0;
  LightingMap global_lighting_;
  std::vector<Rgb> marker_rgb_;        ///< each robot's marker colour measured in the current frame
  std::vector<Timestamp> lost_since_;  ///< when each robot was last seen (or tracking started)
};

}  // namespace morepucks::vision
