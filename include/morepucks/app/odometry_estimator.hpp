// SPDX-License-Identifier: GPL-3.0-or-later
// One robot's pose estimator: an extended Kalman filter over (x, y, theta) and the two wheels'
// scale factors, predicted from the unwrapped wheel step counters and corrected by camera poses at
// the instants their frames were captured. Measurements are kept for a short history in time
// order, so one that arrives late (a camera frame processed after newer counters came) corrects the
// past and the present is predicted again from there. Pure: no clock, thread or I/O
// (docs/experiments.md, "Pose sources").
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "morepucks/model/epuck.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::app {

/// The estimator's model: the robot's wheel geometry and the noise of each measurement.
struct EstimatorConfig {
  EpuckGeometry geometry;                ///< wheel diameter, axle, steps per turn (1000)
  double camera_std_m = 0.002;           ///< camera position noise, per axis
  double camera_heading_std_rad = 0.02;  ///< camera heading noise
  /// Wheel travel noise: a wheel that rolled d metres is off by a variance of wheel_noise_m * |d|.
  double wheel_noise_m = 1.0e-6;
  double scale_std = 0.03;              ///< prior standard deviation of each wheel's scale factor (about 1)
  double scale_walk_1_sqrt_s = 2.0e-4;  ///< random walk of the scale factors, per square-root second
  double pose_walk_m_sqrt_s = 3.0e-4;   ///< random walk of the position (what the wheels do not see)
  double heading_walk_rad_sqrt_s = 2.0e-3;
  double history_s = 0.5;            ///< how late a measurement may come and still be used
  double max_extrapolation_s = 0.3;  ///< counters are extrapolated at their last rate for at most this long
};

/// What the estimator says of the robot at one instant.
struct PoseEstimate {
  Pose2D pose;
  double cos_theta = 1.0;  ///< cos and sin of pose.theta_rad (the filter keeps them)
  double sin_theta = 0.0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< of (x, y, theta)
  double pos_std_m = 0.0;   ///< square root of the position covariance's largest eigenvalue
  Twist2D twist;            ///< from the wheels' last rates and the scale factors
  double left_scale = 1.0;  ///< the wheels' estimated scale factors (1: the configured diameter)
  double right_scale = 1.0;
  std::optional<Timestamp> last_counters;  ///< the newest counters used
  Timestamp last_camera{0};                ///< the newest camera pose used
};

class OdometryEstimator {
 public:
  explicit OdometryEstimator(const EstimatorConfig& config = {});

  /// The counters the robot read at `t` (unwrapped totals, steps). A jump no wheel can make in the
  /// time since the previous counters (a link that reconnected and restarted its totals) restarts
  /// the counting instead of moving the robot.
  void addCounters(Timestamp t, std::int64_t left_steps, std::int64_t right_steps);
  /// A camera pose of the frame captured at `t`.
  void addCamera(Timestamp t, const Pose2D& pose);
  /// While set, camera corrections leave the scale factors alone and the wheels are trusted less
  /// (the robot is pushing something: its wheels turn but it does not move as they say).
  void setSlipping(bool slipping);
  bool slipping() const { return slipping_; }

  /// The estimate at `t` (the newest measurements at or before `t`, predicted to `t`); nullopt
  /// before the camera first saw the robot.
  std::optional<PoseEstimate> estimateAt(Timestamp t);
  /// The counters at `t`, interpolated between the two samples around it (nullopt outside them).
  std::optional<std::pair<double, double>> countersAt(Timestamp t) const;
  /// When the newest counters in the history were read (nullopt: none there).
  std::optional<Timestamp> newestCounters() const {
    return counters_.empty() ? std::nullopt : std::make_optional(counters_.back().t);
  }
  /// Whether any counters came.
  bool hasCounters() const { return have_counters_; }
  /// The normalised innovation squared of the latest camera correction in time (chi-square, 3 dof).
  double lastNis() const { return last_nis_; }
  const EstimatorConfig& config() const { return config_; }

  using Vector = Eigen::Matrix<double, 5, 1>;
  using Matrix = Eigen::Matrix<double, 5, 5>;

 private:
  struct State {
    bool initialised = false;   ///< the camera gave a first pose
    Vector x = Vector::Zero();  ///< x, y, theta, left scale, right scale
    Matrix P = Matrix::Zero();
    double cos_theta = 1.0;  ///< cos and sin of x(2), kept with it (turned by each motion)
    double sin_theta = 0.0;
    Timestamp t{0};
    bool counters_known = false;  ///< left/right hold the counters at t
    double left = 0.0;
    double right = 0.0;
    double sample_left = 0.0;  ///< the counters as last received (at last_counters)
    double sample_right = 0.0;
    double left_rate = 0.0;  ///< steps/s over the last counter interval
    double right_rate = 0.0;
    Timestamp last_counters{0};
    Timestamp last_camera{0};
    double nis = 0.0;
    // Where the covariance was last brought up to date: counters, heading and time then, and the
    // steps extrapolated since (they add uncertainty).
    Timestamp cov_t{0};
    double cov_theta = 0.0;
    double cov_left = 0.0;
    double cov_right = 0.0;
    double extra_left = 0.0;
    double extra_right = 0.0;
  };
  /// Counters as the robot read them.
  struct Counter {
    Timestamp t;
    double left = 0.0;
    double right = 0.0;
  };
  /// A camera pose and the state once it (and everything before it) was applied.
  struct Frame {
    Timestamp t;
    Pose2D pose;
    State after;
  };
  using CounterIt = std::vector<Counter>::const_iterator;
  /// The frames' states brought up to date, then what is older than the history folded into base_.
  void process();
  void fold();
  void applyCounter(State& s, const Counter& c) const;
  /// The frame's pose applied at t; `next`: the first counters after t (or counters_.end()).
  void applyCamera(State& s, Timestamp t, const Pose2D& pose, CounterIt next) const;
  /// The counters at `t` as seen from state `s`: interpolated towards `next` (the first counters at
  /// or after t), else extrapolated at the last rate.
  std::pair<double, double> countersFrom(const State& s, Timestamp t, CounterIt next, bool& extrapolated) const;
  /// The mean moved along the exact arc of the counters' steps from s.t to t.
  void move(State& s, Timestamp t, double left, double right, bool extrapolated) const;
  /// The covariance brought up to s.t: one linearisation over the motion since the last time.
  void propagate(State& s) const;
  void correct(State& s, const Pose2D& z) const;
  static PoseEstimate toEstimate(const State& s, const EstimatorConfig& config);

  EstimatorConfig config_;
  Timestamp history_;       ///< config_.history_s
  Timestamp batch_;         ///< what is folded into base_ at once: a history's length
  double metres_per_step_;  ///< of a wheel of the configured diameter
  double per_axle_;         ///< 1 / axle length
  // The history: counters and frames in time order (at equal times the counters first), each
  // list contiguous, the oldest folded into base_ in batches. Only frames carry a state: the
  // counters between two frames are re-applied from the earlier frame's.
  State base_;  ///< everything up to base_t_ applied
  Timestamp base_t_ = Timestamp::min();
  std::vector<Counter> counters_;
  std::vector<Frame> frames_;
  /// Frames at or after this are out of date (Timestamp::max(): none).
  Timestamp stale_ = Timestamp::max();
  /// When the newest item reaches this, the oldest are due to be folded (their time + history + batch).
  Timestamp fold_due_ = Timestamp::max();
  bool slipping_ = false;
  bool have_counters_ = false;
  double last_nis_ = 0.0;
};

}  // namespace morepucks::app
