// SPDX-License-Identifier: GPL-3.0-or-later
// The camera side of a run (see vision_pipeline.hpp).
#include "vision_pipeline.hpp"

#include <algorithm>
#include <cmath>

namespace morepucks::app {

namespace {

/// Frames and time per frame of two runners together.
vision::ProcessingStats combined(const vision::ProcessingStats& a, const vision::ProcessingStats& b) {
  vision::ProcessingStats out;
  out.frames = a.frames + b.frames;
  out.processing_ms_mean = out.frames == 0 ? 0.0
                                           : (a.processing_ms_mean * static_cast<double>(a.frames) +
                                              b.processing_ms_mean * static_cast<double>(b.frames)) /
                                                 static_cast<double>(out.frames);
  out.processing_ms_max = std::max(a.processing_ms_max, b.processing_ms_max);
  return out;
}

}  // namespace

void VisionPipeline::open(std::unique_ptr<vision::FrameSource> source, SimulatedCameraSource* simulated,
                          const vision::VisionConfig& config) {
  source_ = std::move(source);
  simulated_ = simulated;
  const auto info = source_->info();
  vision::checkFrameSize(config, info.width_px, info.height_px);
}

void VisionPipeline::tap(Recorder* recorder, bool overlay, RecordingSource::LatestTrack latest,
                         std::vector<Runtime::FrameCallback> taps) {
  recording_ = std::make_unique<RecordingSource>(*source_, recorder, overlay, std::move(latest), std::move(taps));
}

void VisionPipeline::build(Publish publish) {
  publish_ = std::move(publish);
  vision::FrameSource& feed = recording_ ? static_cast<vision::FrameSource&>(*recording_) : *source_;
  capture_ = std::make_unique<vision::CaptureRunner>(feed, buffer_);
  std::lock_guard<std::mutex> lock(pipeline_mutex_);
  processing_ = std::make_unique<vision::ProcessingRunner>(buffer_, *tracker_, publish_);
}

void VisionPipeline::run() {
  {
    std::lock_guard<std::mutex> lock(pipeline_mutex_);
    processing_->start();
  }
  capture_->start();
}

void VisionPipeline::stop() {
  if (simulated_ != nullptr) {
    simulated_->close();
  }
  if (capture_) {
    capture_->stop();
  }
  std::lock_guard<std::mutex> lock(pipeline_mutex_);
  if (processing_) {
    processing_->stop();
  }
}

bool VisionPipeline::reconfigure(const vision::VisionConfig& config) {
  if (source_) {
    const auto info = source_->info();
    vision::checkFrameSize(config, info.width_px, info.height_px);
  }
  auto next = std::make_unique<vision::Tracker>(config);  // builds the colour table off the lock
  std::lock_guard<std::mutex> lock(pipeline_mutex_);
  if (!processing_) {
    tracker_ = std::move(next);  // not started yet
    return false;
  }
  processing_->stop();
  processed_before_ = combined(processed_before_, processing_->stats());
  tracker_ = std::move(next);
  processing_ = std::make_unique<vision::ProcessingRunner>(buffer_, *tracker_, publish_);
  processing_->start();
  return true;
}

vision::VisionConfig VisionPipeline::config() const {
  std::lock_guard<std::mutex> lock(pipeline_mutex_);
  return tracker_->config();
}

std::optional<vision::CameraReport> VisionPipeline::cameraReport(const std::string& backend) const {
  if (!source_) {
    return std::nullopt;
  }
  if (const auto* camera = dynamic_cast<const vision::CameraSource*>(source_.get())) {
    return camera->report();
  }
  const auto info = source_->info();
  vision::CameraReport r;
  r.width_px = info.width_px;
  r.height_px = info.height_px;
  r.fps = info.fps;
  r.backend = backend;
  r.warnings.push_back("not a camera: exposure, gain and white balance do not apply");
  return r;
}

bool VisionPipeline::applyImageSettings(const vision::CameraImageSettings& settings) {
  auto* camera = dynamic_cast<vision::CameraSource*>(source_.get());
  if (camera == nullptr) {
    return false;
  }
  camera->requestImageSettings(settings);
  return true;
}

std::optional<vision::MarkerPreview> VisionPipeline::preview(const cv::Mat& frame, RobotId id, int half_px,
                                                             const std::optional<vision::TrackResult>& track,
                                                             const WorldSnapshot& snapshot) const {
  const RobotObservation* o = snapshot.find(id);
  std::optional<Pose2D> pose;
  if (o != nullptr && o->visible) {
    pose = o->pose;
  }
  std::lock_guard<std::mutex> lock(pipeline_mutex_);
  const vision::Tracker& tracker = *tracker_;
  const int index = tracker.config().indexOf(id);
  if (index < 0) {
    return std::nullopt;
  }
  std::optional<Vec2> centre;
  if (track) {
    for (const auto& r : track->robots) {
      if (r.id == id && r.visible) {
        centre = r.image_px;
      }
    }
  }
  if (!centre && o != nullptr && std::isfinite(o->pose.x_m) && std::isfinite(o->pose.y_m)) {
    centre = tracker.calibration().toImage(o->pose.position(), tracker.config().marker.height_m);  // last seen
  }
  if (!centre) {
    return std::nullopt;
  }
  return vision::previewMarker(frame, tracker.classifier(), tracker.calibration(), tracker.config(),
                               static_cast<std::size_t>(index), *centre, half_px, pose);
}

std::string VisionPipeline::captureError() const {
  return capture_ && !capture_->running() ? capture_->error() : std::string();
}

bool VisionPipeline::captureEnded() const {
  return capture_ && !capture_->running() && (capture_->framesCaptured() > 0 || !capture_->error().empty());
}

std::string VisionPipeline::failure() const {
  if (const std::string e = captureError(); !e.empty()) {
    return "capture failed: " + e;
  }
  std::lock_guard<std::mutex> lock(pipeline_mutex_);
  if (processing_ && !processing_->error().empty()) {
    return "processing failed: " + processing_->error();
  }
  return {};
}

std::optional<log::ProcessingMetrics> VisionPipeline::processing() const {
  std::lock_guard<std::mutex> lock(pipeline_mutex_);
  if (!processing_) {
    return std::nullopt;
  }
  const vision::ProcessingStats total = combined(processed_before_, processing_->stats());
  return log::ProcessingMetrics{total.frames, total.processing_ms_mean, total.processing_ms_max, processing_->error()};
}

}  // namespace morepucks::app
