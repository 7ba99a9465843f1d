// SPDX-License-Identifier: GPL-3.0-or-later
// The instruction-set paths of the localizer: the AVX2 colour classification gives exactly the
// baseline's masks, counts and sums, the AVX2 support gather the same pixels and sums; the AVX2 float
// sums give the same poses up to rounding. The environment override.
#include <algorithm>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/model/error.hpp"
#include "morepucks/vision/color_filter.hpp"
#include "morepucks/vision/mock_camera.hpp"
#include "morepucks/vision/simd.hpp"
#include "morepucks/vision/tracker.hpp"

#include "localizer_simd.hpp"
#include "vision_config_builder.hpp"

namespace {

using namespace morepucks;
using namespace morepucks::vision;

struct RowResult {
  std::vector<vision::detail::Word> bits;
  int count = 0;
  std::int64_t sum[3] = {0, 0, 0};
};

RowResult classify(vision::detail::ClassifyRoiFn fn, const ColorClassifier& c, const std::vector<std::uint8_t>& row,
                   int offset, int w, std::uint8_t want) {
  RowResult r;
  r.bits.assign(8, 0);
  fn(c.table(), row.data() + 3 * offset, row.size(), w, 1, want, r.bits.data(), 8, r.count, r.sum);
  return r;
}

/// What the row classifier must compute, pixel by pixel with ColorClassifier::label.
RowResult reference(const ColorClassifier& c, const std::vector<std::uint8_t>& row, int offset, int w,
                    std::uint8_t want) {
  RowResult r;
  r.bits.assign(8, 0);
  for (int x = 0; x < w; ++x) {
    const std::uint8_t* px = row.data() + 3 * (offset + x);
    if (c.label(px) != want) continue;
    r.bits[x / 64] |= vision::detail::Word{1} << (x % 64);
    ++r.count;
    for (int k = 0; k < 3; ++k) r.sum[k] += px[k];
  }
  return r;
}

void expectSame(const RowResult& a, const RowResult& b, const std::string& where) {
  EXPECT_EQ(a.bits, b.bits) << where;
  EXPECT_EQ(a.count, b.count) << where;
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.sum[k], b.sum[k]) << where << " channel " << k;
}

/// Rows of pixels near the palette's colours (scaled, with noise) and random ones; every width from 1
/// to 200 and several start offsets, against the pixel-by-pixel reference.
void checkPath(SimdPath path) {
  const VisionConfig config = test::makeConfig(640, 480, 12);
  const ColorClassifier classifier(config.robots, config.tracking);
  const auto fn = vision::detail::classifyRoiFor(path);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> gain(0.7, 1.3);
  std::normal_distribution<double> noise(0.0, 6.0);
  std::vector<std::uint8_t> row(3 * 240);
  for (std::size_t x = 0; x < row.size() / 3; ++x) {
    const auto& mean = config.robots[rng() % config.robots.size()].color.mean;  // R, G, B
    const bool random = rng() % 4 == 0;
    const double g = gain(rng);
    for (int k = 0; k < 3; ++k) {
      const double v = random ? static_cast<double>(rng() % 256) : g * mean[2 - k] + noise(rng);  // B, G, R
      row[3 * x + k] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
    }
  }
  int hits = 0;
  for (int w = 1; w <= 200; ++w) {
    for (int offset : {0, 1, 5, 40 - w % 40}) {
      for (std::uint8_t want = 1; want <= 12; want += 11) {
        const std::string where = "width " + std::to_string(w) + ", offset " + std::to_string(offset) + ", robot " +
                                  std::to_string(want) + ", path " + std::string(toString(path));
        const RowResult expected = reference(classifier, row, offset, w, want);
        hits += expected.count;
        expectSame(classify(fn, classifier, row, offset, w, want), expected, where);
        if (::testing::Test::HasFailure()) return;
      }
    }
  }
  EXPECT_GT(hits, 1000);  // the rows do hold the robots' colours
}

TEST(SimdPaths, BaselineRowClassifierMatchesThePixelLabels) {
  checkPath(SimdPath::baseline);
}

TEST(SimdPaths, Avx2RowClassifierMatchesThePixelLabels) {
  if (!simdPathSupported(SimdPath::avx2)) GTEST_SKIP() << "this CPU has no AVX2";
  checkPath(SimdPath::avx2);
}

TEST(SimdPaths, BothPathsMeasureTheSamePosesUpToRounding) {
  if (!simdPathSupported(SimdPath::avx2)) GTEST_SKIP() << "this CPU has no AVX2";
  const VisionConfig config = test::makeConfig(640, 480, 12);
  const MockCamera camera(config);
  RenderEffects fx;
  fx.blur_sigma_px = 0.7;
  fx.noise_sigma = 3.0;
  fx.vignetting = 0.2;
  std::vector<MarkerPose> poses;
  for (int i = 0; i < 12; ++i) poses.push_back({RobotId{i + 1}, {0.25 + 0.5 * (i % 4), 0.3 + 0.45 * (i / 4), 0.9 * i}});
  const cv::Mat frame = camera.render(poses, fx);
  Tracker baseline(config), avx2(config);
  baseline.setSimdPath(SimdPath::baseline);
  avx2.setSimdPath(SimdPath::avx2);
  const TrackResult a = baseline.process(frame, Timestamp{0});
  const TrackResult b = avx2.process(frame, Timestamp{0});
  ASSERT_EQ(a.robots.size(), 12u);
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    EXPECT_TRUE(a.robots[i].visible) << "robot " << i + 1;
    EXPECT_EQ(a.robots[i].visible, b.robots[i].visible) << "robot " << i + 1;
    EXPECT_NEAR(a.robots[i].pose.x_m, b.robots[i].pose.x_m, 1e-7) << "robot " << i + 1;
    EXPECT_NEAR(a.robots[i].pose.y_m, b.robots[i].pose.y_m, 1e-7) << "robot " << i + 1;
    // The AVX2 weight sums, moments and model-fit cost add eight pixels at a time with fused
    // multiply-adds: the same pose up to single-precision rounding (far below a micrometre).
    EXPECT_NEAR(a.robots[i].pose.theta_rad, b.robots[i].pose.theta_rad, 1e-5) << "robot " << i + 1;
  }
}

/// Sets an environment variable for the scope of a test and restores it.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_) {
      ::setenv(name_, old_->c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(SimdPaths, EnvironmentChoosesThePath) {
  {
    const ScopedEnv env("MOREPUCKS_VISION_SIMD", "baseline");
    EXPECT_EQ(defaultSimdPath(), SimdPath::baseline);
    const VisionConfig config = test::makeConfig(640, 480, 2);
    EXPECT_EQ(Tracker(config).simdPath(), SimdPath::baseline);
  }
  {
    const ScopedEnv env("MOREPUCKS_VISION_SIMD", "auto");
    EXPECT_EQ(defaultSimdPath(), simdPathSupported(SimdPath::avx2) ? SimdPath::avx2 : SimdPath::baseline);
  }
  {
    const ScopedEnv env("MOREPUCKS_VISION_SIMD", "sse9");
    try {
      defaultSimdPath();
      ADD_FAILURE() << "an unknown path was accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("MOREPUCKS_VISION_SIMD"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("sse9"), std::string::npos) << e.what();
    }
  }
  if (!simdPathSupported(SimdPath::avx2)) {
    const ScopedEnv env("MOREPUCKS_VISION_SIMD", "avx2");
    EXPECT_THROW(defaultSimdPath(), InvalidArgument);
    const VisionConfig config = test::makeConfig(640, 480, 2);
    EXPECT_THROW(Tracker(config).setSimdPath(SimdPath::avx2), InvalidArgument);
  }
}

}  // namespace
