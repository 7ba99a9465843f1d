// SPDX-License-Identifier: GPL-3.0-or-later
// Frame sources behind one interface: a real camera, a video file, and the mock camera.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "morepucks/model/types.hpp"

namespace morepucks::vision {

/// One captured image. `stamp` is the capture time (time since the source was opened for live
/// sources; the presentation time for files and mock sources).
struct Frame {
  cv::Mat image;  ///< 8-bit BGR
  Timestamp stamp{0};
  std::uint64_t index = 0;
  /// When the capture thread received the frame from its source (the epoch until it did). Latency
  /// is measured from here: `stamp` is on the source's own time base (file presentation time).
  std::chrono::steady_clock::time_point received{};
};

/// Describes what a source delivers.
struct SourceInfo {
  std::string description;
  int width_px = 0;
  int height_px = 0;
  double fps = 0.0;
  std::int64_t frame_count = -1;  ///< -1 when unknown or endless
};

/// A producer of frames. read() is called from one thread at a time (the capture thread).
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Next frame; false at the end of the stream. @throws IoError when the device fails.
  virtual bool read(Frame& frame) = 0;
  virtual SourceInfo info() const = 0;
  /// After read() returned false: why the stream ended before its announced end (a truncated
  /// file), or "" when it ended as expected.
  virtual std::string endProblem() const { return {}; }
};

/// Settings for a V4L2/UVC camera. Unset optionals leave the camera's own value. Disable the
/// automatics for tracking: auto white balance changes the marker colours, which are the robots' IDs.
struct CameraSettings {
  std::string device = "0";  ///< device index ("0") or path ("/dev/video2")
  int width_px = 640;
  int height_px = 480;
  double fps = 30.0;
  std::string fourcc = "MJPG";        ///< "" keeps the default
  std::optional<bool> auto_exposure;  ///< false = manual exposure
  std::optional<double> exposure;     ///< driver units
  std::optional<double> gain;
  std::optional<bool> auto_white_balance;
  std::optional<double> white_balance_k;  ///< colour temperature, kelvin
};

/// The settings a camera can change between two frames, while an experiment runs (resolution,
/// frame rate and pixel format need the device reopened). Unset: left as they are.
struct CameraImageSettings {
  std::optional<bool> auto_exposure;
  std::optional<double> exposure;  ///< driver units
  std::optional<double> gain;
  std::optional<bool> auto_white_balance;
  std::optional<double> white_balance_k;  ///< kelvin
};
CameraImageSettings imageSettingsOf(const CameraSettings& settings);

/// What the camera reports back after the settings were applied (-1 when not supported).
struct CameraReport {
  int width_px = -1, height_px = -1;
  double fps = -1, auto_exposure = -1, exposure = -1, gain = -1, auto_white_balance = -1, white_balance_k = -1;
  std::string backend;
  std::vector<std::string> warnings;  ///< settings the driver did not accept
};

/// A live camera through cv::VideoCapture (V4L2 backend on Linux). Timestamps are steady-clock time
/// since open, taken when each frame is grabbed.
class CameraSource : public FrameSource {
 public:
  /// Opens and configures the camera. @throws IoError when it cannot be opened.
  explicit CameraSource(const CameraSettings& settings);
  ~CameraSource() override;
  bool read(Frame& frame) override;
  SourceInfo info() const override;
  /// What the driver reports it uses now (after the last applied settings). Thread-safe.
  CameraReport report() const;
  /// Exposure, gain and white balance to apply before the next frame is grabbed (on the capture
  /// thread; the device is never touched from two threads). report() shows the result once applied.
  /// Thread-safe; a newer request replaces one not yet applied.
  void requestImageSettings(const CameraImageSettings& settings);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How a video file is replayed.
enum class Pacing {
  as_fast_as_possible,  ///< decode as fast as the consumer reads
  real_time             ///< sleep so frames are delivered at the file's frame rate
};

/// A video file. Timestamps are index / fps (the file's nominal rate), so replays are reproducible.
class VideoFileSource : public FrameSource {
 public:
  /// @throws IoError when the file is missing or cannot be decoded.
  explicit VideoFileSource(const std::string& path, Pacing pacing = Pacing::as_fast_as_possible);
  ~VideoFileSource() override;
  bool read(Frame& frame) override;
  SourceInfo info() const override;
  /// True when the stream ended before the frame count announced by the container.
  bool truncated() const;
  /// "video \"<path>\" is truncated: N of M frames could be decoded" when truncated(), else "".
  std::string endProblem() const override;
  std::uint64_t framesRead() const { return next_index_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  Pacing pacing_;
  SourceInfo info_;
  std::uint64_t next_index_ = 0;
  bool ended_ = false;
};

/// Frames computed by a function of time (the mock camera, or the simulator's renderer).
class GeneratedSource : public FrameSource {
 public:
  using Generator = std::function<cv::Mat(Timestamp stamp, std::uint64_t index)>;
  /// `frame_count` < 0 = endless. With `pacing` real_time frames are delivered at `fps`.
  GeneratedSource(Generator generator, double fps, std::int64_t frame_count, Pacing pacing, SourceInfo info);
  bool read(Frame& frame) override;
  SourceInfo info() const override { return info_; }

 private:
  Generator generator_;
  double fps_;
  std::int64_t frame_count_;
  Pacing pacing_;
  SourceInfo info_;
  std::uint64_t next_index_ = 0;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace morepucks::vision
