// SPDX-License-Identifier: GPL-3.0-or-later
// The pose estimator's share of an experiment's control tick: one ControlLoop tick of 16 e-pucks
// in a ring (consensus_formation, the occlusion-hand experiment's law) on camera poses, and the
// PoseFusion update of one camera frame of the same 16 robots with the step counters that came
// with it, in the same run. Results in docs/benchmarks.md ("Pose fusion").
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/app/pose_fusion.hpp"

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

void BM_ControlTick16(benchmark::State& state) {
  app::ControlLoop loop(ring16());
  std::uint64_t n = 0;
  for (auto _ : state) {
    // Every frame is a tick: the stamps advance by one control period each time.
    WorldSnapshot s = frameOf(n);
    s.stamp = fromSeconds(static_cast<double>(n) * 0.05);
    benchmark::DoNotOptimize(loop.process(s, {}));
    ++n;
  }
  state.SetLabel("one control tick, 16 robots");
}
BENCHMARK(BM_ControlTick16);

void BM_PoseFusion16(benchmark::State& state) {
  app::PoseFusion fusion(ring16());
  std::uint64_t n = 0;
  std::vector<app::OdometrySample> samples;
  for (auto _ : state) {
    samples.clear();
    const double t = static_cast<double>(n) / 30.0;
    countersAt(t - 0.01, samples);
    countersAt(t + 0.01, samples);  // one of them newer than the frame: the history re-runs
    benchmark::DoNotOptimize(fusion.update(frameOf(n), samples));
    ++n;
  }
  state.SetLabel("one camera frame, 16 robots");
}
BENCHMARK(BM_PoseFusion16);

}  // namespace

BENCHMARK_MAIN();
