// SPDX-License-Identifier: GPL-3.0-or-later
// The poses a run's controllers get: the camera's alone ("pose_source": "camera"), or each robot's
// camera poses fused with its wheel step counters by its own OdometryEstimator ("fused"), with the
// wheel-slip watch that compares what the wheels did with what the camera saw. Deterministic: the
// runtime calls it on every processed frame with the counters received meanwhile, and `replay`
// calls it on the logged frames and counters (odometry.csv) with the same results.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "morepucks/app/experiment.hpp"
#include "morepucks/app/odometry_estimator.hpp"
#include "morepucks/model/event.hpp"
#include "morepucks/model/snapshot.hpp"

namespace morepucks::app {

/// A robot's step counters as read by the robot (unwrapped totals) at `t` (run clock).
struct OdometrySample {
  RobotId robot;
  Timestamp t{0};
  std::int64_t left_steps = 0;
  std::int64_t right_steps = 0;
};

/// How the wheel-slip watch decides (docs/experiments.md, "Pose sources").
struct SlipWatch {
  double window_s = 0.4;       ///< camera displacement against wheel displacement over this long
  double threshold_m = 0.015;  ///< ... disagreeing by more than this
  int checks_to_begin = 3;     ///< consecutive checks over the threshold: wheel_slip
  int checks_to_clear = 5;     ///< consecutive checks under half of it: wheel_slip_cleared
};

/// The estimator's model of an experiment robot: its wheel geometry (wheel_diameter_m, axle_length_m).
EstimatorConfig estimatorConfigFor(const ExperimentRobot& robot);

class PoseFusion {
 public:
  explicit PoseFusion(const Experiment& experiment);

  /// A robot added or changed (its wheel geometry). Its estimator starts afresh.
  void setRobot(const ExperimentRobot& robot);
  void removeRobot(RobotId id);
  /// The snapshot the controllers get from the camera's `camera` and the counters that came since
  /// the previous call. Camera source: `camera` itself. Fused: every robot whose counters have come
  /// and whom the camera has seen gets the estimate at the frame's stamp, `fused` when the camera
  /// sees it in this frame, `predicted` when not; the others keep the camera's observation.
  WorldSnapshot update(const WorldSnapshot& camera, const std::vector<OdometrySample>& samples);
  /// wheel_slip and wheel_slip_cleared since the last call (wheel_slip's reason: the discrepancy in m).
  std::vector<Event> takeEvents();
  bool fused() const { return fused_; }

  struct RobotReport {
    double left_scale = 1.0;  ///< the estimator's online wheel scale factors
    double right_scale = 1.0;
    std::size_t slips = 0;  ///< wheel_slip events
    bool slipping = false;
  };
  std::map<RobotId, RobotReport> report() const;

 private:
  /// A camera pose kept for the slip watch, with the counters at its instant once they are known.
  struct SeenPose {
    Timestamp t;
    Pose2D pose;
    std::optional<std::pair<double, double>> counters;
    /// cos and sin of pose.theta_rad, once the filter's heading at t gave them (a small turn from it).
    std::optional<std::pair<double, double>> cos_sin;
  };
  struct Robot {
    OdometryEstimator estimator;
    std::deque<SeenPose> camera;  ///< recent camera poses, for the slip watch
    Timestamp checked{-1};
    int over = 0;
    int under = 0;
    std::size_t slips = 0;
    double left_scale = 1.0;
    double right_scale = 1.0;
  };
  Robot& robot(RobotId id);
  /// `o` (the camera's observation) replaced by the estimate at `stamp`, where there is one
  /// (returned, nullopt where there is none).
  std::optional<PoseEstimate> fuse(Robot& r, RobotObservation& o, Timestamp stamp);
  void watchSlip(RobotId id, Robot& r);

  bool fused_ = true;
  SlipWatch slip_;
  std::map<RobotId, EstimatorConfig> configs_;
  std::unordered_map<RobotId, Robot> robots_;
  std::vector<Event> events_;
};

}  // namespace morepucks::app
