// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli calibrate: colour-calibration helper.
//   calibrate --video FILE [--frame N] --at X,Y [--radius PX] [--config FILE --id N]
//   calibrate --image FILE --at X,Y ...
//   calibrate --config FILE            (only check that the configured colours are distinguishable)
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/vision/color_calibration.hpp"
#include "morepucks/vision/frame_source.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

namespace {
struct CalibrateArgs {
  std::string video;
  std::string image;
  std::string config;
  std::int64_t frame = 0;
  std::vector<double> at;
  double radius_px = 6.0;
  std::optional<int> id;
};

cv::Mat loadFrame(const CalibrateArgs& a) {
  if (!a.image.empty()) {
    cv::Mat img = cv::imread(a.image, cv::IMREAD_COLOR);
    if (img.empty()) throw IoError(fmt::format("cannot read image \"{}\"", a.image));
    return img;
  }
  vision::VideoFileSource source(a.video);
  vision::Frame f;
  while (source.read(f)) {
    if (static_cast<std::int64_t>(f.index) == a.frame) return f.image;
  }
  throw InvalidArgument(fmt::format("video \"{}\" has no frame {}", a.video, a.frame));
}
}  // namespace

void addCalibrateCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("calibrate", "Measure a marker colour around a point; warn about confusable colours");
  auto a = std::make_shared<CalibrateArgs>();
  auto* video = sub->add_option("--video", a->video, "Video to sample from")->check(inputFile());
  auto* image = sub->add_option("--image", a->image, "Image to sample from")->check(inputFile());
  video->excludes(image);
  sub->add_option("--frame", a->frame, "Frame index in --video")->check(CLI::NonNegativeNumber);
  sub->add_option("--at", a->at, "Pixel X,Y at the centre of the marker colour")->delimiter(',')->expected(2);
  sub->add_option("--radius", a->radius_px, "Sampling radius in pixels")->check(CLI::Range(0.5, 200.0));
  sub->add_option("--config", a->config, "Vision config: check its colours (and --id's new colour) for conflicts");
  sub->add_option("--id", a->id, "Robot id in --config whose colour the sample replaces");
  sub->footer("Prints {\"mean\": [R,G,B], \"std\": [R,G,B]} ready to paste into a config's robot \"color\".");
  commands.push_back(
      {sub, [a]() {
         std::optional<vision::VisionConfig> cfg;
         if (!a->config.empty()) cfg = vision::loadVisionConfig(a->config);
         if (a->at.empty()) {
           if (!cfg) throw InvalidArgument("give --at X,Y with --video/--image, or --config to check");
         } else {
           if (a->video.empty() && a->image.empty()) throw InvalidArgument("--at needs --video or --image");
           const cv::Mat frame = loadFrame(*a);
           const auto m = vision::sampleColor(frame, cv::Point2d(a->at[0], a->at[1]), a->radius_px);
           nlohmann::ordered_json j;
           j["mean"] = {std::round(m.mean[0] * 10) / 10, std::round(m.mean[1] * 10) / 10,
                        std::round(m.mean[2] * 10) / 10};
           j["std"] = {std::round(m.std[0] * 10) / 10, std::round(m.std[1] * 10) / 10, std::round(m.std[2] * 10) / 10};
           fmt::print("{}\n", j.dump());
           if (cfg && a->id) {
             const int idx = cfg->indexOf(RobotId{*a->id});
             if (idx < 0) throw InvalidArgument(fmt::format("robot {} is not in {}", *a->id, a->config));
             cfg->robots[static_cast<std::size_t>(idx)].color = m;
           }
         }
         int warnings = 0;
         if (cfg) {
           for (const auto& c : vision::findColorConflicts(*cfg)) {
             fmt::print(stderr, "warning: {}\n", c.message);
             ++warnings;
           }
           if (warnings == 0) {
             fmt::print(stderr, "the {} colours are distinguishable by the tracker's classifier\n", cfg->robots.size());
           }
         }
         return warnings > 0 ? kExitFailed : kExitOk;  // (colours that cannot be told apart: bad input)
       }});
}

}  // namespace morepucks::cli
