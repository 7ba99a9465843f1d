// SPDX-License-Identifier: GPL-3.0-or-later
// Per-run recording in an output folder: poses.csv, odometry.csv, commands.csv, events.csv, truth.csv (simulated
// source), experiment.json, metrics.json and optionally video.avi. Rows reach the files as whole
// lines, so a crash (even SIGKILL) loses at most the rows of the last unflushed batch and never
// leaves a partial line. Thread-safe.
#pragma once

#include <memory>
#include <mutex>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/pose_fusion.hpp"
#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/event_log.hpp"
#include "morepucks/model/snapshot.hpp"

namespace morepucks::app {

inline constexpr const char* kPosesHeader =
    "frame,t,robot,x_m,y_m,theta_rad,vx_m_s,vy_m_s,omega_rad_s,visible,age_s,source,pos_std_m";
/// poses.csv as runs before the pose sources wrote it (no source, no pos_std_m: camera rows only).
inline constexpr const char* kPosesHeaderV1 = "frame,t,robot,x_m,y_m,theta_rad,vx_m_s,vy_m_s,omega_rad_s,visible,age_s";
/// odometry.csv: the step counters as received (t: when the robot read them), and the frame at whose
/// processing they were first used.
inline constexpr const char* kOdometryHeader = "t,robot,left_steps,right_steps,frame";
inline constexpr const char* kCommandsHeader =
    "t,frame,step,robot,kind,ux,uy,v_m_s,omega_rad_s,cmd_left_steps_s,cmd_right_steps_s,left_steps_s,"
    "right_steps_s,gate";

/// One poses.csv row (exact round-trip formatting).
std::string formatPoseRow(const WorldSnapshot& snapshot, const RobotObservation& robot);
/// One odometry.csv row.
std::string formatOdometryRow(const OdometrySample& sample, std::uint64_t frame);
/// One commands.csv row (exact round-trip formatting).
std::string formatCommandRow(const TickResult& tick, const RobotCommand& command);

class Recorder {
 public:
  /// Creates the files in `dir` (which must not hold an earlier run). @throws IoError
  Recorder(const std::string& dir, bool truth, bool flush_every_row = false);

  /// The camera's row of every robot of `camera`, then the estimator's row (source fused or
  /// predicted) of every robot of `estimated` that has one.
  void poses(const WorldSnapshot& camera, const WorldSnapshot& estimated);
  void poses(const WorldSnapshot& camera) { poses(camera, camera); }
  /// The counters first used at the frame numbered `frame`.
  void odometry(std::uint64_t frame, const std::vector<OdometrySample>& samples);
  void truth(Timestamp stamp, const std::vector<RobotObservation>& robots);
  void commands(const TickResult& tick);
  void event(const Event& event);
  /// Opens video.avi at the first frame. @throws IoError
  void frame(const cv::Mat& bgr, double fps);
  void flush();
  /// Finishes video.avi (further frames are dropped).
  void closeVideo();
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::mutex mutex_;
  std::unique_ptr<log::CsvWriter> poses_;
  std::unique_ptr<log::CsvWriter> odometry_;
  std::unique_ptr<log::CsvWriter> commands_;
  std::unique_ptr<log::EventLog> events_;
  std::unique_ptr<log::CsvWriter> truth_;
  cv::VideoWriter video_;
  bool video_closed_ = false;
};

}  // namespace morepucks::app
