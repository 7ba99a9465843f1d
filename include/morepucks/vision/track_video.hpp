// SPDX-License-Identifier: GPL-3.0-or-later
// Offline tracking of a recorded video (what `morepucks-cli track` runs).
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "morepucks/vision/track_accuracy.hpp"

namespace morepucks::vision {

struct TrackVideoOptions {
  std::string video_path;
  std::string config_path;
  std::string out_csv;     ///< frame,t,robot,x_m,y_m,theta_rad,visible
  std::string stats_json;  ///< "" = none
  std::string truth_csv;   ///< ground truth (same columns as out_csv); "" = none. Adds accuracy to the stats
  bool overwrite = false;  ///< replace an existing out_csv / stats_json
  bool progress = true;    ///< progress bar on stderr
  const std::atomic<bool>* interrupt = nullptr;
};

struct TrackVideoStats {
  std::uint64_t frames = 0;
  std::uint64_t robot_frames = 0;
  std::uint64_t visible_robot_frames = 0;
  double processing_ms_mean = 0;  ///< filter + localize + track per frame (no decoding)
  double processing_ms_p99 = 0;
  double processing_ms_max = 0;
  double decode_ms_mean = 0;
  std::uint64_t dropped_frames = 0;  ///< offline replay never drops; kept for the stats contract
  std::uint64_t full_scans = 0;
  std::uint64_t rejected_jumps = 0;
  double wall_time_s = 0;
  bool interrupted = false;
  std::uint64_t flips_corrected = 0;                 ///< headings turned by pi to agree with the previous frames
  std::map<std::string, std::uint64_t> not_visible;  ///< robot-frames not visible, by "robot id: reason"
  std::uint64_t events = 0;                          ///< tracking events raised (robot_lost, colour_drift, ...)
  bool has_accuracy = false;                         ///< truth_csv was given
  TrackAccuracy accuracy;
};

/// Tracks every frame of a video. The CSV is written under a temporary name and renamed only when
/// the whole video was processed, so a failed or interrupted run never leaves a file that looks
/// complete. @throws IoError (missing, unreadable or truncated video; output not writable),
/// ConfigError (bad config, frame size mismatch, empty robot list).
TrackVideoStats trackVideo(const TrackVideoOptions& options);

/// Renders the stats as the JSON document written by --stats.
std::string statsToJson(const TrackVideoStats& stats);

}  // namespace morepucks::vision
