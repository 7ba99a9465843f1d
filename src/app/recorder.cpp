// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/recorder.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "morepucks/log/csv_writer.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::app {

std::string formatPoseRow(const WorldSnapshot& s, const RobotObservation& r) {
  const std::string std_m = r.source == PoseSource::camera ? std::string() : fmt::format("{}", r.pos_std_m);
  if (!r.visible && !isFinite(r.pose)) {
    return fmt::format("{},{},{},,,,,,,0,{},{},{}", s.sequence, toSeconds(s.stamp), r.id.value, r.age_s,
                       toString(r.source), std_m);
  }
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}", s.sequence, toSeconds(s.stamp), r.id.value, r.pose.x_m,
                     r.pose.y_m, r.pose.theta_rad, r.velocity.vx_m_s, r.velocity.vy_m_s, r.velocity.omega_rad_s,
                     r.visible ? 1 : 0, r.age_s, toString(r.source), std_m);
}

std::string formatOdometryRow(const OdometrySample& o, std::uint64_t frame) {
  return fmt::format("{},{},{},{},{}", toSeconds(o.t), o.robot.value, o.left_steps, o.right_steps, frame);
}

std::string formatCommandRow(const TickResult& t, const RobotCommand& c) {
  return fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}", toSeconds(t.stamp), t.sequence, t.control_step,
                     c.id.value, control::toString(c.command.kind), c.command.planar.x, c.command.planar.y,
                     c.command.v_m_s, c.command.omega_rad_s, c.command.left_steps_s, c.command.right_steps_s,
                     c.wheels.left_steps_s, c.wheels.right_steps_s, toString(c.gate));
}

Recorder::Recorder(const std::string& dir, bool truth, bool flush_every_row) : dir_(dir) {
  const auto path = [&](const char* name) { return (std::filesystem::path(dir) / name).string(); };
  const std::size_t batch = flush_every_row ? 1 : 16 * 1024;
  const auto delay = std::chrono::milliseconds(flush_every_row ? 0 : 200);
  poses_ = std::make_unique<log::CsvWriter>(path("poses.csv"), kPosesHeader, false, batch, delay);
  odometry_ = std::make_unique<log::CsvWriter>(path("odometry.csv"), kOdometryHeader, false, batch, delay);
  commands_ = std::make_unique<log::CsvWriter>(path("commands.csv"), kCommandsHeader, false, batch, delay);
  events_ = std::make_unique<log::EventLog>(path("events.csv"), false, delay);
  if (truth) {
    truth_ = std::make_unique<log::CsvWriter>(path("truth.csv"), "t,robot,x_m,y_m,theta_rad", false, batch, delay);
  }
}

void Recorder::poses(const WorldSnapshot& camera, const WorldSnapshot& estimated) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& r : camera.robots) {
    poses_->writeRow(formatPoseRow(camera, r));
  }
  for (const auto& r : estimated.robots) {
    if (r.source != PoseSource::camera) {
      poses_->writeRow(formatPoseRow(estimated, r));
    }
  }
}

void Recorder::odometry(std::uint64_t frame, const std::vector<OdometrySample>& samples) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& o : samples) {
    odometry_->writeRow(formatOdometryRow(o, frame));
  }
}

void Recorder::truth(Timestamp stamp, const std::vector<RobotObservation>& robots) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!truth_) {
    return;
  }
  for (const auto& r : robots) {
    truth_->writeRow(
        fmt::format("{},{},{},{},{}", toSeconds(stamp), r.id.value, r.pose.x_m, r.pose.y_m, r.pose.theta_rad));
  }
}

void Recorder::commands(const TickResult& tick) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& c : tick.commands) {
    commands_->writeRow(formatCommandRow(tick, c));
  }
}

void Recorder::event(const Event& event) {
  std::lock_guard<std::mutex> lock(mutex_);
  events_->write(event);
}

void Recorder::frame(const cv::Mat& bgr, double fps) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (video_closed_) {
    return;
  }
  if (!video_.isOpened()) {
    const std::string path = (std::filesystem::path(dir_) / "video.avi").string();
    if (!video_.open(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, bgr.size(), true)) {
      throw IoError(path + ": cannot open the video writer (MJPG)");
    }
  }
  video_.write(bgr);
}

void Recorder::closeVideo() {
  std::lock_guard<std::mutex> lock(mutex_);
  video_closed_ = true;
  if (video_.isOpened()) {
    video_.release();
  }
}

void Recorder::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  poses_->flush();
  odometry_->flush();
  commands_->flush();
  events_->flush();
  if (truth_) {
    truth_->flush();
  }
}

}  // namespace morepucks::app
