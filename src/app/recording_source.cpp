// SPDX-License-Identifier: GPL-3.0-or-later
// The recording tap: frames to subscribers and to video.avi, with the tracking overlay.
#include "recording_source.hpp"

#include <string>

#include <opencv2/imgproc.hpp>

namespace morepucks::app {

RecordingSource::RecordingSource(vision::FrameSource& inner, Recorder* recorder, bool overlay, LatestTrack latest,
                                 std::vector<Runtime::FrameCallback> taps)
    : inner_(inner), recorder_(recorder), overlay_(overlay), latest_(std::move(latest)), taps_(std::move(taps)) {}

bool RecordingSource::read(vision::Frame& frame) {
  if (!inner_.read(frame)) {
    return false;
  }
  for (const auto& tap : taps_) {
    tap(frame.image, frame.stamp);
  }
  if (recorder_ == nullptr) {
    return true;
  }
  if (!overlay_) {
    recorder_->frame(frame.image, inner_.info().fps);
    return true;
  }
  cv::Mat img = frame.image.clone();
  if (auto t = latest_()) {
    for (const auto& r : t->robots) {
      if (r.visible) {
        const cv::Point p(static_cast<int>(r.image_px.x), static_cast<int>(r.image_px.y));
        cv::circle(img, p, 12, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
        cv::putText(img, std::to_string(r.id.value), p + cv::Point(10, -10), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                    cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
      }
    }
  }
  recorder_->frame(img, inner_.info().fps);
  return true;
}

}  // namespace morepucks::app
