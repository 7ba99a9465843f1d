// SPDX-License-Identifier: GPL-3.0-or-later
// Vision benchmarks (one core: cv::setNumThreads(1)). Frames come from the mock camera.
//   FilterLocalize/<width>/<robots>   full-frame single-pass filter + ROI localisation (cold tracker)
//   FilterLocalizeBaseline/...        the same with the localizer's baseline (SSE2) path instead of AVX2
//   TrackWarm/<width>/<robots>        steady-state tracking (local windows around the last poses)
//   FilterOnly/<width>/<robots>       the single-pass colour filter + blob search alone
//   InRangeContours/<width>/<robots>  baseline (a): cv::inRange per colour + findContours + moments
//   Aruco/<width>/<markers>           baseline (b): cv::aruco::detectMarkers on as many 4x4 markers
//   SumFloor/<width>                  baseline (c): one cv::sum over the frame
//   BuildLut/<robots>                 rebuilding the colour lookup table
//   ClassifyRoi/<path>                the localizer's colour mask of one 640x480 marker ROI (0 baseline, 1 AVX2)
// Results and ratios: docs/benchmarks.md, section "Vision".
#include <cmath>
#include <map>
#include <memory>
#include <optional>

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "morepucks/model/json_reader.hpp"
#include "morepucks/vision/color_filter.hpp"
#include "morepucks/vision/mock_camera.hpp"
#include "morepucks/vision/tracker.hpp"

#include "roi_pixels.hpp"
#include "vision_config_builder.hpp"

namespace {

using namespace morepucks;
using namespace morepucks::vision;

// The vision tests' palette of 12 colours, with a slightly wider colour spread (std 5).
VisionConfig makeConfig(int width, int robots) {
  return test::makeConfig(width, width * 3 / 4, robots, 0.0, 5.0);
}

std::vector<MarkerPose> poses(int robots) {
  std::vector<MarkerPose> out;
  for (int i = 0; i < robots; ++i) {
    out.push_back({RobotId{i + 1}, {0.25 + 0.5 * (i % 4), 0.3 + 0.45 * std::floor(i / 4.0), 0.7 * i}});
  }
  return out;
}

struct Scene {
  VisionConfig config;
  cv::Mat frame;
};

const Scene& scene(int width, int robots) {
  static std::map<std::pair<int, int>, std::unique_ptr<Scene>> cache;
  auto& s = cache[{width, robots}];
  if (!s) {
    s = std::make_unique<Scene>();
    s->config = makeConfig(width, robots);
    const MockCamera cam(s->config);
    RenderEffects fx;
    fx.blur_sigma_px = 0.7;
    fx.noise_sigma = 3.0;
    fx.vignetting = 0.2;
    s->frame = cam.render(poses(robots), fx);
  }
  return *s;
}

void oneCore() {
  cv::setNumThreads(1);
}

void BM_FilterLocalize(benchmark::State& state) {
  oneCore();
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  Tracker tracker(s.config);
  int visible = 0;
  for (auto _ : state) {
    tracker.reset();  // no history: full-frame filter, then localisation in every ROI
    const auto r = tracker.process(s.frame, Timestamp{0});
    benchmark::DoNotOptimize(r.robots.data());
    visible = 0;
    for (const auto& x : r.robots) visible += x.visible ? 1 : 0;
  }
  state.counters["visible"] = visible;
}

void BM_TrackWarm(benchmark::State& state) {
  oneCore();
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  Tracker tracker(s.config);
  tracker.process(s.frame, Timestamp{0});
  std::int64_t k = 1;
  int visible = 0;
  for (auto _ : state) {
    const auto r = tracker.process(s.frame, fromSeconds(static_cast<double>(k++) / 30.0));
    benchmark::DoNotOptimize(r.robots.data());
    visible = 0;
    for (const auto& x : r.robots) visible += x.visible ? 1 : 0;
  }
  state.counters["visible"] = visible;
}

void BM_FilterOnly(benchmark::State& state) {
  oneCore();
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const ColorClassifier classifier(s.config.robots, s.config.tracking);
  ColorScan scan(s.config.robots.size());
  const double side_px = 0.06 * static_cast<double>(s.frame.cols) / 2.0 * 0.93;
  std::size_t blobs = 0;
  for (auto _ : state) {
    scan.scanAll(classifier, s.frame, cv::Rect(0, 0, s.frame.cols, s.frame.rows));
    blobs = 0;
    for (std::size_t i = 0; i < s.config.robots.size(); ++i) {
      blobs += findBlobs(scan.samples(i), s.frame.size(), side_px, 5, 1).size();
    }
    benchmark::DoNotOptimize(blobs);
  }
  state.counters["blobs"] = static_cast<double>(blobs);
}

void BM_InRangeContours(benchmark::State& state) {
  oneCore();
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  cv::Mat mask;
  int found = 0;
  for (auto _ : state) {
    found = 0;
    for (const auto& r : s.config.robots) {
      const auto& m = r.color.mean;
      const double k = 4.5 * 5.0 + 30.0;  // box wide enough for the vignetting of the frame
      cv::inRange(s.frame, cv::Scalar(m[2] - k, m[1] - k, m[0] - k), cv::Scalar(m[2] + k, m[1] + k, m[0] + k), mask);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      double best = 0;
      cv::Point2d c;
      for (const auto& ct : contours) {
        const cv::Moments mo = cv::moments(ct);
        if (mo.m00 > best) {
          best = mo.m00;
          c = {mo.m10 / mo.m00, mo.m01 / mo.m00};
        }
      }
      found += best > 0 ? 1 : 0;
      benchmark::DoNotOptimize(c);
    }
  }
  state.counters["found"] = found;
}

void BM_Aruco(benchmark::State& state) {
  oneCore();
  const int width = static_cast<int>(state.range(0)), n = static_cast<int>(state.range(1));
  const int height = width * 3 / 4;
  // Markers of the size of the coloured squares plus a white quiet zone, on a noisy white floor.
  const int px = std::max(24, static_cast<int>(std::lround(0.075 * width / 2.0)));
  cv::Mat frame(height, width, CV_8UC3, cv::Scalar(225, 232, 236));
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto pts = poses(n);
  for (int i = 0; i < n; ++i) {
    cv::Mat marker;
    cv::aruco::drawMarker(dict, i, px, marker, 1);
    cv::Mat bgr;
    cv::cvtColor(marker, bgr, cv::COLOR_GRAY2BGR);
    const int x = static_cast<int>(pts[i].pose.x_m / 2.0 * width) - px / 2;
    const int y = static_cast<int>((1.0 - pts[i].pose.y_m / 1.5) * height) - px / 2;
    bgr.copyTo(frame(cv::Rect(x, y, px, px)));
  }
  cv::Mat noise(frame.size(), CV_16SC3);
  cv::RNG rng(1);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 3.0);
  cv::Mat f16;
  frame.convertTo(f16, CV_16SC3);
  f16 += noise;
  f16.convertTo(frame, CV_8UC3);
  cv::GaussianBlur(frame, frame, cv::Size(), 0.7);
  const auto params = cv::aruco::DetectorParameters::create();
  std::size_t detected = 0;
  for (auto _ : state) {
    cv::Mat grey;
    cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(grey, dict, corners, ids, params);
    detected = ids.size();
    benchmark::DoNotOptimize(corners.data());
  }
  state.counters["detected"] = static_cast<double>(detected);
  state.counters["marker_px"] = px;
}

void BM_BuildLut(benchmark::State& state) {
  const Scene& s = scene(640, static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const ColorClassifier classifier(s.config.robots, s.config.tracking);
    benchmark::DoNotOptimize(&classifier);
  }
}

void BM_SumFloor(benchmark::State& state) {
  oneCore();
  const Scene& s = scene(static_cast<int>(state.range(0)), 8);
  for (auto _ : state) {
    const cv::Scalar sum = cv::sum(s.frame);
    benchmark::DoNotOptimize(sum);
  }
}

void BM_ClassifyRoi(benchmark::State& state) {
  const Scene& s = scene(640, 12);
  Tracker tracker(s.config);
  const cv::Rect roi = tracker.process(s.frame, Timestamp{0}).robots[0].roi_px;
  std::vector<vision::detail::Word> bits(static_cast<std::size_t>(roi.height) * 8);
  int count = 0;
  for (auto _ : state) {
    std::int64_t sum[3] = {0, 0, 0};
    count = vision::detail::classifyRoi(tracker.classifier(), tracker.lighting(0), 0,
                                        s.frame.ptr<std::uint8_t>(roi.y) + 3 * roi.x, s.frame.step[0], roi.width,
                                        roi.height, bits.data(), 8, sum);
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(bits.data());
  }
  state.counters["pixels"] = roi.area();
  state.counters["colour"] = count;
}

void sizes(benchmark::internal::Benchmark* b) {
  for (int w : {640, 1280}) {
    for (int n : {2, 8, 12}) b->Args({w, n});
  }
}

BENCHMARK(BM_FilterLocalize)->Apply(sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackWarm)->Apply(sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FilterOnly)->Apply(sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_InRangeContours)->Apply(sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Aruco)->Apply(sizes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BuildLut)->Arg(2)->Arg(12)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClassifyRoi);
BENCHMARK(BM_SumFloor)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
