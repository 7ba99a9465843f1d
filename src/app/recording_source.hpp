// SPDX-License-Identifier: GPL-3.0-or-later
// The recording tap of a run: a frame source that passes every frame through, hands it to the
// frame subscribers and records it in video.avi, optionally with the latest tracking drawn over it.
#pragma once

#include <functional>
#include <optional>
#include <vector>

#include "morepucks/app/recorder.hpp"
#include "morepucks/app/runtime.hpp"
#include "morepucks/vision/frame_source.hpp"
#include "morepucks/vision/tracker.hpp"

namespace morepucks::app {

class RecordingSource : public vision::FrameSource {
 public:
  using LatestTrack = std::function<std::optional<vision::TrackResult>()>;
  /// `recorder` null: no video; `overlay`: draw `latest()` on the recorded frames.
  RecordingSource(vision::FrameSource& inner, Recorder* recorder, bool overlay, LatestTrack latest,
                  std::vector<Runtime::FrameCallback> taps);
  bool read(vision::Frame& frame) override;
  vision::SourceInfo info() const override { return inner_.info(); }
  std::string endProblem() const override { return inner_.endProblem(); }

 private:
  vision::FrameSource& inner_;
  Recorder* recorder_;
  bool overlay_;
  LatestTrack latest_;
  std::vector<Runtime::FrameCallback> taps_;
};

}  // namespace morepucks::app
