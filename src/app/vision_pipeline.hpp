// SPDX-License-Identifier: GPL-3.0-or-later
// The camera side of a run: the frame source (camera, video file or simulated camera) behind its
// recording tap, the drop-oldest frame buffer, the tracker with the capture and processing
// runners, the tracker's reconfiguration while running (marker colours, arena corners), the
// camera's report and image settings, and the marker preview. Thread-safe.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "morepucks/app/simulated_world.hpp"
#include "morepucks/log/run_metrics.hpp"
#include "morepucks/vision/frame_source.hpp"
#include "morepucks/vision/marker_preview.hpp"
#include "morepucks/vision/runners.hpp"
#include "morepucks/vision/tracker.hpp"

#include "recording_source.hpp"

namespace morepucks::app {

class VisionPipeline {
 public:
  using Publish = vision::ProcessingRunner::Publish;
  explicit VisionPipeline(const vision::VisionConfig& config) : tracker_(std::make_unique<vision::Tracker>(config)) {}

  /// Takes the source (`simulated`: the same source when it is the simulated camera) and checks
  /// `config` against its frame size. @throws ConfigError
  void open(std::unique_ptr<vision::FrameSource> source, SimulatedCameraSource* simulated,
            const vision::VisionConfig& config);
  vision::SourceInfo info() const { return source_->info(); }
  /// Puts the recording tap between the source and the capture runner.
  void tap(Recorder* recorder, bool overlay, RecordingSource::LatestTrack latest,
           std::vector<Runtime::FrameCallback> taps);
  /// Builds the runners; every processed frame goes to `publish` (on the processing thread).
  void build(Publish publish);
  /// Starts processing, then capture.
  void run();
  /// Ends the source, then stops capture and processing.
  void stop();

  /// Replaces the tracker's configuration; frames in between wait in the buffer. true when a
  /// running processing runner was replaced (false: not started yet). @throws ConfigError
  bool reconfigure(const vision::VisionConfig& config);
  vision::VisionConfig config() const;
  /// @see Runtime::cameraReport; `backend` names a source that is not a camera.
  std::optional<vision::CameraReport> cameraReport(const std::string& backend) const;
  bool applyImageSettings(const vision::CameraImageSettings& settings);
  /// @see Runtime::markerPreview, from the latest track and snapshot.
  std::optional<vision::MarkerPreview> preview(const cv::Mat& frame, RobotId id, int half_px,
                                               const std::optional<vision::TrackResult>& track,
                                               const WorldSnapshot& snapshot) const;

  /// The capture error once capture ended with one ("" otherwise).
  std::string captureError() const;
  /// Capture ended: the source ended (a video file) or failed.
  bool captureEnded() const;
  /// "processing failed: ..." / "capture failed: ..." or "".
  std::string failure() const;
  std::uint64_t framesCaptured() const { return capture_ ? capture_->framesCaptured() : 0; }
  double captureRate_hz() const { return capture_ ? capture_->captureRate_hz() : 0.0; }
  std::uint64_t droppedFrames() const { return buffer_.dropped(); }
  /// nullopt before build().
  std::optional<log::ProcessingMetrics> processing() const;

 private:
  std::unique_ptr<vision::FrameSource> source_;
  SimulatedCameraSource* simulated_ = nullptr;
  std::unique_ptr<RecordingSource> recording_;
  vision::FrameBuffer buffer_{2};
  std::unique_ptr<vision::CaptureRunner> capture_;
  Publish publish_;
  mutable std::mutex pipeline_mutex_;  // the tracker and the processing runner that uses it
  std::unique_ptr<vision::Tracker> tracker_;
  std::unique_ptr<vision::ProcessingRunner> processing_;
  vision::ProcessingStats processed_before_;  // by processing runners retired by reconfigure()
};

}  // namespace morepucks::app
