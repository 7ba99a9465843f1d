// SPDX-License-Identifier: GPL-3.0-or-later
// The pose estimator's share of an experiment's control tick, in one run: one ControlLoop tick of
// 16 e-pucks in a ring (consensus_formation, the occlusion-hand experiment's law) on camera poses,
// the PoseFusion update of one camera frame of the same 16 robots with the step counters that came
// with it, and the tracker's work on one 640 x 480 frame of 12 markers (the most colours the test
// palette tells apart; 16 would cost more), and the recording of one frame's poses and one tick's
// commands. Results in docs/benchmarks.md ("Pose fusion").
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include <benchmark/benchmark.h>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/app/pose_fusion.hpp"
#include "morepucks/app/recorder.hpp"
#include "morepucks/vision/mock_camera.hpp"
#include "morepucks/vision/tracker.hpp"

#include "vision_config_builder.hpp"

namespace {

using namespace morepucks;

constexpr int kRobots = 16;
constexpr double kPi = 3.14159265358979323846;

app::Experiment ring16() {
  app::Experiment e = app::loadExperiment(std::string(MOREPUCKS_CONFIG_DIR) + "/experiments/occlusion-hand.json");
  const app::ExperimentRobot model = e.robots.front();
  const vision::RobotVisionConfig colour = e.vision.robots.front();
  e.robots.clear();
  e.vision.robots.clear();
  for (int k = 0; k < kRobots; ++k) {
    app::ExperimentRobot r = model;
    r.id = RobotId{k + 1};
    const double a = 2.0 * kPi * k / kRobots;
    r.initial_pose = Pose2D{1.0 + 0.4 * std::cos(a), 0.75 + 0.4 * std::sin(a), a + 0.5 * kPi};
    e.robots.push_back(r);
    vision::RobotVisionConfig c = colour;
    c.id = r.id;
    e.vision.robots.push_back(c);
  }
  return e;
}

/// Frame `n` (30 Hz) of the 16 robots turning round the ring at 5 cm/s, all seen.
WorldSnapshot frameOf(std::uint64_t n) {
  WorldSnapshot s;
  s.sequence = n;
  const double t = static_cast<double>(n) / 30.0;
  s.stamp = fromSeconds(t);
  for (int k = 0; k < kRobots; ++k) {
    const double a = 2.0 * kPi * k / kRobots + 0.125 * t;
    RobotObservation o;
    o.id = RobotId{k + 1};
    o.visible = true;
    o.pose = {1.0 + 0.4 * std::cos(a), 0.75 + 0.4 * std::sin(a), a + 0.5 * kPi};
    s.robots.push_back(o);
  }
  return s;
}

/// The counters of every robot read at `t_s` (50 Hz streaming: about two per frame).
void countersAt(double t_s, std::vector<app::OdometrySample>& out) {
  for (int k = 0; k < kRobots; ++k) {
    const auto outer = static_cast<std::int64_t>(400.0 * t_s);
    const auto inner = static_cast<std::int64_t>(360.0 * t_s);
    out.push_back({RobotId{k + 1}, fromSeconds(t_s), inner, outer});
  }
}

/// A minute of frames and of the counters that come with each (made before the timing starts).
struct Recording {
  std::vector<WorldSnapshot> frames;
  std::vector<std::vector<app::OdometrySample>> samples;
};

const Recording& minute() {
  static const Recording r = [] {
    Recording out;
    for (std::uint64_t n = 0; n < 1800; ++n) {
      out.frames.push_back(frameOf(n));
      const double t = static_cast<double>(n) / 30.0;
      std::vector<app::OdometrySample> samples;
      countersAt(t - 0.01, samples);
      countersAt(t + 0.01, samples);  // one of them newer than the frame: the history re-runs
      out.samples.push_back(std::move(samples));
    }
    return out;
  }();
  return r;
}

void BM_ControlTick16(benchmark::State& state) {
  const Recording& rec = minute();
  auto loop = std::make_unique<app::ControlLoop>(ring16());
  std::size_t n = 0;
  for (auto _ : state) {
    if (n == rec.frames.size()) {  // a minute done: start again (not timed)
      state.PauseTiming();
      loop = std::make_unique<app::ControlLoop>(ring16());
      n = 0;
      state.ResumeTiming();
    }
    // Every frame is a tick: the stamps advance by one control period each time.
    WorldSnapshot s = rec.frames[n];
    s.stamp = fromSeconds(static_cast<double>(n) * 0.05);
    benchmark::DoNotOptimize(loop->process(s, {}));
    ++n;
  }
  state.SetLabel("one control tick, 16 robots");
}
BENCHMARK(BM_ControlTick16);

void BM_PoseFusion16(benchmark::State& state) {
  const Recording& rec = minute();
  auto fusion = std::make_unique<app::PoseFusion>(ring16());
  std::size_t n = 0;
  for (auto _ : state) {
    if (n == rec.frames.size()) {
      state.PauseTiming();
      fusion = std::make_unique<app::PoseFusion>(ring16());
      n = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(fusion->update(rec.frames[n], rec.samples[n]));
    ++n;
  }
  state.SetLabel("one camera frame, 16 robots");
}
BENCHMARK(BM_PoseFusion16);

void BM_RecordFrame16(benchmark::State& state) {
  // poses.csv (the camera's rows and the estimator's) of one frame and commands.csv of one tick.
  const auto dir = std::filesystem::temp_directory_path() / ("morepucks-bench-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    app::Recorder recorder(dir.string(), false);
    app::PoseFusion fusion(ring16());
    app::ControlLoop loop(ring16());
    std::vector<app::OdometrySample> samples;
    countersAt(0.0, samples);
    fusion.update(frameOf(0), samples);
    samples.clear();
    countersAt(0.04, samples);
    const WorldSnapshot camera = frameOf(1);
    const WorldSnapshot fused = fusion.update(camera, samples);
    const app::TickResult tick = *loop.process(fused, {});
    for (auto _ : state) {
      recorder.poses(camera, fused);
      recorder.commands(tick);
    }
  }
  std::filesystem::remove_all(dir);
  state.SetLabel("one frame's poses and one tick's commands recorded, 16 robots");
}
BENCHMARK(BM_RecordFrame16);

/// The tracking benchmarks' camera and frame: 12 markers on a 640 x 480 image, blurred and noisy.
vision::VisionConfig twelveMarkerConfig() {
  return vision::test::makeConfig(640, 480, 12, 0.0, 5.0);
}
cv::Mat twelveMarkerFrame(const vision::VisionConfig& config) {
  std::vector<vision::MarkerPose> markers;
  for (int i = 0; i < 12; ++i) {
    markers.push_back({RobotId{i + 1}, {0.25 + 0.5 * (i % 4), 0.3 + 0.45 * std::floor(i / 4.0), 0.7 * i}});
  }
  vision::RenderEffects fx;
  fx.blur_sigma_px = 0.7;
  fx.noise_sigma = 3.0;
  return vision::MockCamera(config).render(markers, fx);
}

void BM_TrackFrame12(benchmark::State& state) {
  cv::setNumThreads(1);
  const vision::VisionConfig config = twelveMarkerConfig();
  const cv::Mat frame = twelveMarkerFrame(config);
  vision::Tracker tracker(config);
  tracker.process(frame, Timestamp{0});
  std::int64_t k = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tracker.process(frame, fromSeconds(static_cast<double>(k++) / 30.0)));
  }
  state.SetLabel("one camera frame tracked, 12 markers, 640 x 480");
}
BENCHMARK(BM_TrackFrame12);

void BM_TickShare16(benchmark::State& state) {
  // The four parts interleaved, each timed on its own inside every iteration, so that the VM's
  // speed drifting between benchmarks cancels out of the share: per iteration two control ticks
  // and three frames (tracked, fused, recorded), the lab's 30 fps at 20 Hz control.
  cv::setNumThreads(1);
  const Recording& rec = minute();
  const vision::VisionConfig config = twelveMarkerConfig();
  const cv::Mat image = twelveMarkerFrame(config);
  vision::Tracker tracker(config);
  tracker.process(image, Timestamp{0});
  const auto dir = std::filesystem::temp_directory_path() / ("morepucks-share-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  double fusion_s = 0.0;
  double track_s = 0.0;
  double record_s = 0.0;
  double control_s = 0.0;
  double total_s = 0.0;
  {
    app::Recorder recorder(dir.string(), false);
    auto fusion = std::make_unique<app::PoseFusion>(ring16());
    auto loop = std::make_unique<app::ControlLoop>(ring16());
    std::size_t n = 0;
    std::int64_t k = 1;
    using Clock = std::chrono::steady_clock;
    const auto since = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
    for (auto _ : state) {
      WorldSnapshot fused;
      for (int frame = 0; frame < 3; ++frame, ++n) {
        if (n == rec.frames.size()) {
          fusion = std::make_unique<app::PoseFusion>(ring16());
          loop = std::make_unique<app::ControlLoop>(ring16());
          n = 0;
        }
        auto t0 = Clock::now();
        benchmark::DoNotOptimize(tracker.process(image, fromSeconds(static_cast<double>(k++) / 30.0)));
        const double tr = since(t0);
        track_s += tr;
        total_s += tr;
        t0 = Clock::now();
        fused = fusion->update(rec.frames[n], rec.samples[n]);
        const double f = since(t0);
        fusion_s += f;
        total_s += f;
        t0 = Clock::now();
        recorder.poses(rec.frames[n], fused);
        const double rc = since(t0);
        record_s += rc;
        total_s += rc;
      }
      for (int tick = 0; tick < 2; ++tick) {
        const auto t0 = Clock::now();
        const std::optional<app::TickResult> result = loop->process(fused, {});
        if (result) {
          recorder.commands(*result);
        }
        const double c = since(t0);
        control_s += c;
        total_s += c;
        fused.stamp += fromSeconds(0.05);
      }
    }
  }
  std::filesystem::remove_all(dir);
  state.counters["fusion_share_pct"] = 100.0 * fusion_s / total_s;
  const auto frames = static_cast<double>(3 * state.iterations());
  state.counters["fusion_us_per_frame"] = 1e6 * fusion_s / frames;
  state.counters["track_us_per_frame"] = 1e6 * track_s / frames;
  state.counters["poses_us_per_frame"] = 1e6 * record_s / frames;
  state.counters["control_us_per_tick"] = 1e6 * control_s / (2.0 * static_cast<double>(state.iterations()));
  state.SetLabel("2 ticks and 3 frames of 16 robots, interleaved: the fusion's share of the compute");
}
BENCHMARK(BM_TickShare16)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
