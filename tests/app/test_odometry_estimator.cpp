// SPDX-License-Identifier: GPL-3.0-or-later
// The odometry estimator against independent oracles: the closed-form motion of a differential
// drive (straight line, circular arc), a run with zero camera latency (the same measurements
// arriving late give the same estimate; stamping them on arrival is visibly worse), and the
// covariance's consistency (normalised estimation error squared within its chi-square bounds over
// Monte-Carlo runs of the estimator's own model).
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "morepucks/app/odometry_estimator.hpp"
#include "morepucks/model/angles.hpp"

namespace morepucks::app {
namespace {

constexpr double kPi = 3.14159265358979323846;

Timestamp at(double t_s) {
  return fromSeconds(t_s);
}

/// The closed form of a differential drive with constant wheel speeds (m/s) from `p0` after t_s.
Pose2D closedForm(const Pose2D& p0, double vl, double vr, double axle_m, double t_s) {
  const double v = 0.5 * (vl + vr);
  const double w = (vr - vl) / axle_m;
  if (std::abs(w) < 1e-12) {
    return {p0.x_m + v * t_s * std::cos(p0.theta_rad), p0.y_m + v * t_s * std::sin(p0.theta_rad), p0.theta_rad};
  }
  const double r = v / w;
  const double th = p0.theta_rad + w * t_s;
  return {p0.x_m + r * (std::sin(th) - std::sin(p0.theta_rad)), p0.y_m - r * (std::cos(th) - std::cos(p0.theta_rad)),
          wrapToPi(th)};
}

/// Feeds counters of constant wheel speeds (steps/s, whole steps) every `period_s` from 0 to t_end,
/// and one exact camera pose at 0; returns the estimate at t_end.
PoseEstimate driveBlind(const Pose2D& start, double left_steps_s, double right_steps_s, double t_end) {
  EstimatorConfig c;
  c.camera_std_m = 1e-6;
  c.camera_heading_std_rad = 1e-6;
  OdometryEstimator e(c);
  e.addCounters(at(0.0), 0, 0);
  e.addCamera(at(0.0), start);
  for (double t = 0.1; t <= t_end + 1e-9; t += 0.1) {
    e.addCounters(at(t), std::llround(left_steps_s * t), std::llround(right_steps_s * t));
  }
  return *e.estimateAt(at(t_end));
}

TEST(OdometryEstimator, AStraightLineIsTheClosedForm) {
  const Pose2D start{0.5, 0.4, 0.3};
  const PoseEstimate e = driveBlind(start, 500, 500, 2.0);
  const EpuckGeometry g;
  const double v = 500 * kPi * g.wheel_diameter_m / 1000.0;
  const Pose2D truth = closedForm(start, v, v, g.axle_m, 2.0);
  EXPECT_NEAR(e.pose.x_m, truth.x_m, 1e-9);
  EXPECT_NEAR(e.pose.y_m, truth.y_m, 1e-9);
  EXPECT_NEAR(angleDifference(e.pose.theta_rad, truth.theta_rad), 0.0, 1e-9);
  EXPECT_GT(e.pos_std_m, 1e-4) << "two seconds unseen leave some uncertainty";
}

TEST(OdometryEstimator, AnArcIsTheClosedForm) {
  const Pose2D start{1.0, 0.7, -1.0};
  const PoseEstimate e = driveBlind(start, 300, 600, 2.0);
  const EpuckGeometry g;
  const double m = kPi * g.wheel_diameter_m / 1000.0;
  const Pose2D truth = closedForm(start, 300 * m, 600 * m, g.axle_m, 2.0);
  EXPECT_NEAR(e.pose.x_m, truth.x_m, 1e-9);
  EXPECT_NEAR(e.pose.y_m, truth.y_m, 1e-9);
  EXPECT_NEAR(angleDifference(e.pose.theta_rad, truth.theta_rad), 0.0, 1e-9);
  // The twist from the wheels' rates.
  EXPECT_NEAR(e.twist.omega_rad_s, (600 - 300) * m / g.axle_m, 1e-9);
}

TEST(OdometryEstimator, CountersThatRestartDoNotMoveTheRobot) {
  OdometryEstimator e;
  e.addCounters(at(0.0), 1000, 1000);
  e.addCamera(at(0.0), {1.0, 0.75, 0.0});
  e.addCounters(at(0.1), 30000, -25000);  // a new link's totals
  e.addCounters(at(0.2), 30000, -25000);
  const PoseEstimate p = *e.estimateAt(at(0.2));
  EXPECT_NEAR(p.pose.x_m, 1.0, 1e-6);
  EXPECT_NEAR(p.pose.y_m, 0.75, 1e-6);
}

TEST(OdometryEstimator, NothingBeforeTheCameraFirstSeesTheRobot) {
  OdometryEstimator e;
  e.addCounters(at(0.0), 0, 0);
  e.addCounters(at(0.1), 50, 50);
  EXPECT_FALSE(e.estimateAt(at(0.1)).has_value());
  EXPECT_TRUE(e.hasCounters());
}

/// A robot driving a varying path: its true poses, and its measurements.
struct Recording {
  struct Counters {
    double t;
    std::int64_t l;
    std::int64_t r;
  };
  struct Camera {
    double t;
    Pose2D z;
  };
  std::vector<Counters> counters;
  std::vector<Camera> camera;
  std::vector<std::pair<double, Pose2D>> truth;  ///< at every camera time
};

/// Wheel speeds that change every second; the true body moves with wheel scales `sl`, `sr`, its
/// wheels' travel and its pose disturbed as the estimator's model says (EstimatorConfig's noises).
Recording record(std::uint32_t seed, double sl, double sr, double camera_std_m, double heading_std_rad,
                 double t_end = 6.0) {
  const EstimatorConfig model;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const EpuckGeometry g;
  const double m = kPi * g.wheel_diameter_m / 1000.0;
  Recording rec;
  Pose2D p{1.0, 0.75, 0.2};
  double left = 0.0;
  double right = 0.0;
  const double dt = 0.001;
  double next_counters = 0.0;
  double next_camera = 0.0;
  for (double t = 0.0; t <= t_end + 1e-9; t += dt) {
    const int phase = static_cast<int>(t);
    const double ls = 300.0 + 150.0 * std::sin(1.3 * phase + 0.5 * seed);
    const double rs = 300.0 + 150.0 * std::cos(0.7 * phase + 0.3 * seed);
    if (t + 1e-12 >= next_counters) {
      rec.counters.push_back(
          {t, static_cast<std::int64_t>(std::floor(left)), static_cast<std::int64_t>(std::floor(right))});
      next_counters += 0.1;
    }
    if (t + 1e-12 >= next_camera) {
      rec.camera.push_back({t,
                            {p.x_m + camera_std_m * n(rng), p.y_m + camera_std_m * n(rng),
                             wrapToPi(p.theta_rad + heading_std_rad * n(rng))}});
      rec.truth.emplace_back(t, p);
      next_camera += 1.0 / 30.0;
    }
    const double dl = sl * ls * m * dt;
    const double dr = sr * rs * m * dt;
    const double nl = dl + std::sqrt(model.wheel_noise_m * std::abs(dl)) * n(rng);
    const double nr = dr + std::sqrt(model.wheel_noise_m * std::abs(dr)) * n(rng);
    p = closedForm(p, nl / dt, nr / dt, g.axle_m, dt);
    p.x_m += model.pose_walk_m_sqrt_s * std::sqrt(dt) * n(rng);
    p.y_m += model.pose_walk_m_sqrt_s * std::sqrt(dt) * n(rng);
    p.theta_rad = wrapToPi(p.theta_rad + model.heading_walk_rad_sqrt_s * std::sqrt(dt) * n(rng));
    sl += model.scale_walk_1_sqrt_s * std::sqrt(dt) * n(rng);
    sr += model.scale_walk_1_sqrt_s * std::sqrt(dt) * n(rng);
    left += ls * dt;
    right += rs * dt;
  }
  return rec;
}

double positionError(const PoseEstimate& e, const Pose2D& truth) {
  return std::hypot(e.pose.x_m - truth.x_m, e.pose.y_m - truth.y_m);
}

TEST(OdometryEstimator, ALateCameraPoseCorrectsThePastAsIfItHadComeOnTime) {
  const Recording rec = record(3, 1.02, 1.015, 0.0015, 0.015);
  const double latency = 0.08;  // the frame is processed 80 ms after capture: newer counters came meanwhile
  OdometryEstimator on_time;
  OdometryEstimator late;
  OdometryEstimator stamped_on_arrival;  // what ignoring the latency would do
  std::size_t c = 0;
  double worst_on_time = 0.0;
  double worst_arrival = 0.0;
  for (std::size_t k = 0; k < rec.camera.size(); ++k) {
    const auto& frame = rec.camera[k];
    // Everything received by the time this frame is processed.
    while (c < rec.counters.size() && rec.counters[c].t <= frame.t + latency) {
      late.addCounters(at(rec.counters[c].t), rec.counters[c].l, rec.counters[c].r);
      stamped_on_arrival.addCounters(at(rec.counters[c].t), rec.counters[c].l, rec.counters[c].r);
      ++c;
    }
    late.addCamera(at(frame.t), frame.z);
    stamped_on_arrival.addCamera(at(frame.t + latency), frame.z);
    // The zero-latency run has the same measurements, added in time order.
    for (const auto& cn : rec.counters) {
      if (cn.t > (k == 0 ? -1.0 : rec.camera[k - 1].t + latency) && cn.t <= frame.t + latency) {
        on_time.addCounters(at(cn.t), cn.l, cn.r);
      }
    }
    on_time.addCamera(at(frame.t), frame.z);
    const auto a = on_time.estimateAt(at(frame.t));
    const auto b = late.estimateAt(at(frame.t));
    const auto n = stamped_on_arrival.estimateAt(at(frame.t));
    ASSERT_TRUE(a && b);
    EXPECT_NEAR(a->pose.x_m, b->pose.x_m, 1e-9) << "frame " << k;
    EXPECT_NEAR(a->pose.y_m, b->pose.y_m, 1e-9) << "frame " << k;
    EXPECT_NEAR(a->pos_std_m, b->pos_std_m, 1e-12) << "frame " << k;
    if (frame.t > 1.0 && n) {
      worst_on_time = std::max(worst_on_time, positionError(*b, rec.truth[k].second));
      worst_arrival = std::max(worst_arrival, positionError(*n, rec.truth[k].second));
    }
  }
  EXPECT_LT(worst_on_time, 0.004);
  EXPECT_GT(worst_arrival, 2.0 * worst_on_time) << "stamping frames on arrival should show the latency";
}

TEST(OdometryEstimator, LearnsTheWheelsAndBridgesTwoSecondsUnseen) {
  const Recording rec = record(5, 1.02, 1.025, 0.0015, 0.015, 12.0);
  OdometryEstimator e;
  std::size_t c = 0;
  double worst = 0.0;
  for (std::size_t k = 0; k < rec.camera.size(); ++k) {
    const auto& frame = rec.camera[k];
    while (c < rec.counters.size() && rec.counters[c].t <= frame.t + 0.05) {
      e.addCounters(at(rec.counters[c].t), rec.counters[c].l, rec.counters[c].r);
      ++c;
    }
    const bool hidden = frame.t >= 9.0 && frame.t < 11.0;
    if (!hidden) {
      e.addCamera(at(frame.t), frame.z);
    }
    const auto p = e.estimateAt(at(frame.t));
    ASSERT_TRUE(p);
    if (hidden) {
      worst = std::max(worst, positionError(*p, rec.truth[k].second));
      EXPECT_LT(std::abs(radToDeg(angleDifference(p->pose.theta_rad, rec.truth[k].second.theta_rad))), 3.0);
      EXPECT_LT(p->pos_std_m, 0.02) << "the gate would stop it";
    }
  }
  EXPECT_LT(worst, 0.01);
  const auto end = e.estimateAt(at(12.0));
  EXPECT_NEAR(end->left_scale, 1.02, 0.005);
  EXPECT_NEAR(end->right_scale, 1.025, 0.005);
}

TEST(OdometryEstimator, ItsCovarianceIsConsistent) {
  // Monte-Carlo runs of the estimator's own model: wheel scales drawn from its prior, camera noise
  // as configured. The mean NEES over the runs at a time must lie within the chi-square bounds
  // (3 dof, 99 %), at every checked time.
  const EstimatorConfig config;
  const int runs = 40;
  const std::vector<double> checks{1.0, 2.5, 4.0, 5.5};
  std::vector<double> nees_sum(checks.size(), 0.0);
  std::mt19937 draw(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int run = 0; run < runs; ++run) {
    const double sl = 1.0 + config.scale_std * n(draw);
    const double sr = 1.0 + config.scale_std * n(draw);
    const Recording rec =
        record(100 + static_cast<std::uint32_t>(run), sl, sr, config.camera_std_m, config.camera_heading_std_rad);
    OdometryEstimator e(config);
    std::size_t c = 0;
    std::size_t next_check = 0;
    for (std::size_t k = 0; k < rec.camera.size() && next_check < checks.size(); ++k) {
      const auto& frame = rec.camera[k];
      while (c < rec.counters.size() && rec.counters[c].t <= frame.t + 0.05) {
        e.addCounters(at(rec.counters[c].t), rec.counters[c].l, rec.counters[c].r);
        ++c;
      }
      e.addCamera(at(frame.t), frame.z);
      if (frame.t + 1e-9 >= checks[next_check]) {
        const auto p = e.estimateAt(at(frame.t));
        const Pose2D& t = rec.truth[k].second;
        const Eigen::Vector3d err(p->pose.x_m - t.x_m, p->pose.y_m - t.y_m,
                                  angleDifference(p->pose.theta_rad, t.theta_rad));
        nees_sum[next_check] += err.dot(p->covariance.inverse() * err);
        ++next_check;
      }
    }
  }
  // chi-square with 3 * runs = 120 dof, 0.5 % and 99.5 % quantiles, divided by the runs.
  const double lower = 84.0 / runs;
  const double upper = 163.6 / runs;
  for (std::size_t i = 0; i < checks.size(); ++i) {
    const double mean = nees_sum[i] / runs;
    EXPECT_GT(mean, lower) << "at t = " << checks[i] << " s: the covariance is too pessimistic";
    EXPECT_LT(mean, upper) << "at t = " << checks[i] << " s: the covariance is too optimistic";
  }
}

}  // namespace
}  // namespace morepucks::app
