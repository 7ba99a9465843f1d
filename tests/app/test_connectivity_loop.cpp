// SPDX-License-Identifier: GPL-3.0-or-later
// The lambda_2 estimator of chapter 4 inside the experiment loop: snapshots of a still group at the
// uneven stamps of a 30 fps camera (control ticks every 33 or 67 ms at 20 Hz) must give estimates
// that follow the Fiedler value of the true weighted graph, as at even ticks.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/control/graph.hpp"

#include "support/test_support.hpp"

namespace morepucks::app {
namespace {

/// The shipped experiment with its robots drawn `scale` of the way to their centroid.
Experiment connectivityExperiment(double scale) {
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/thesis-connectivity.json"));
  Vec2 c;
  for (const auto& r : e.robots) {
    c += r.initial_pose->position() * (1.0 / static_cast<double>(e.robots.size()));
  }
  for (auto& r : e.robots) {
    const Vec2 p = c + (r.initial_pose->position() - c) * scale;
    r.initial_pose = Pose2D{p.x, p.y, r.initial_pose->theta_rad};
  }
  return e;
}

/// The weighted lambda_2 of the experiment's initial poses (the oracle: an eigen-decomposition).
double trueLambda2(const Experiment& e) {
  std::vector<Vec2> p;
  for (const auto& r : e.robots) {
    p.push_back(r.initial_pose->position());
  }
  return control::fiedler(
             control::laplacian(control::weightedAdjacency(p, e.channel.sensing_range_m, e.channel.weight_threshold)))
      .lambda2;
}

/// Feeds the loop snapshots of the still group at the camera's frame stamps (frame_period_s, plus a
/// fixed capture latency) for duration_s; returns every robot's lambda2_estimate of the last tick.
/// Robots listed in `hidden` are not visible after 1 s (as the tracker loses touching markers).
std::vector<double> estimatesAfter(const Experiment& e, double frame_period_s, double duration_s,
                                   const std::vector<int>& hidden = {}) {
  ControlLoop loop(e);
  std::vector<double> last;
  for (int k = 0; k * frame_period_s <= duration_s; ++k) {
    WorldSnapshot snap;
    snap.stamp = fromSeconds(k * frame_period_s + 0.005);
    snap.sequence = static_cast<std::uint64_t>(k);
    for (const auto& r : e.robots) {
      RobotObservation o;
      o.id = r.id;
      o.pose = *r.initial_pose;
      o.visible = k * frame_period_s < 1.0 || std::find(hidden.begin(), hidden.end(), r.id.value) == hidden.end();
      o.age_s = o.visible ? 0.0 : k * frame_period_s - 1.0;
      snap.robots.push_back(o);
    }
    const auto tick = loop.process(snap, {});
    if (!tick) {
      continue;
    }
    last.clear();
    for (const auto& c : tick->commands) {
      for (const auto& d : c.diagnostics) {
        if (d.name == "lambda2_estimate") {
          last.push_back(d.value);
        }
      }
    }
  }
  return last;
}

TEST(ConnectivityInTheLoop, UnevenCameraTicksGiveTheEstimatesOfEvenTicks) {
  for (const double scale : {1.0, 0.5}) {
    const Experiment e = connectivityExperiment(scale);
    const double truth = trueLambda2(e);
    const auto even = estimatesAfter(e, 1.0 / 20.0, 20.0);    // a tick every frame, dt = 50 ms
    const auto uneven = estimatesAfter(e, 1.0 / 30.0, 20.0);  // dt alternates 67 / 33 ms
    ASSERT_EQ(even.size(), e.robots.size());
    ASSERT_EQ(uneven.size(), e.robots.size());
    for (std::size_t i = 0; i < even.size(); ++i) {
      EXPECT_NEAR(uneven[i], even[i], 0.02 * even[i]) << "scale " << scale << " robot " << i;
      if (scale < 1.0) {  // the k4 term biases the estimate up, most at small lambda2 (1.1 against 0.66)
        EXPECT_NEAR(uneven[i], truth, 0.2 * truth) << "robot " << i;
      }
    }
  }
}

TEST(ConnectivityInTheLoop, ARobotWhoseNeighboursAreLostDrivesItsEstimateToK3OverK2) {
  // The mechanism of the experiment's runaway estimates: robots that the tracker no longer sees are
  // gated and neither move nor send; the one left alone integrates Eq. 4.5 without neighbours,
  // v -> 0, z2 -> 0 and lambda2^i -> k3 / k2 (= 7 with the shipped gains).
  const Experiment e = connectivityExperiment(0.5);
  const auto est = estimatesAfter(e, 1.0 / 30.0, 20.0, {1, 2, 3});
  ASSERT_EQ(est.size(), 1U) << "only the visible robot runs";
  EXPECT_GT(est[0], 0.9 * 7.0);
}

}  // namespace
}  // namespace morepucks::app
