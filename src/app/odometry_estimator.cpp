// SPDX-License-Identifier: GPL-3.0-or-later
// One robot's pose estimator (see odometry_estimator.hpp): the differential drive's motion model
// from the step counters, the camera correction, and the time-ordered history that lets a late
// measurement correct the past.
#include "morepucks/app/odometry_estimator.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

#include "morepucks/model/angles.hpp"

namespace morepucks::app {

namespace {

constexpr double kPi = 3.14159265358979323846;

double seconds(Timestamp d) {
  return toSeconds(d);
}

}  // namespace

OdometryEstimator::OdometryEstimator(const EstimatorConfig& config) : config_(config) {}

void OdometryEstimator::setSlipping(bool slipping) {
  slipping_ = slipping;
}

void OdometryEstimator::addCounters(Timestamp t, std::int64_t left_steps, std::int64_t right_steps) {
  Item item;
  item.t = t;
  item.left = static_cast<double>(left_steps);
  item.right = static_cast<double>(right_steps);
  have_counters_ = true;
  insert(std::move(item));
}

void OdometryEstimator::addCamera(Timestamp t, const Pose2D& pose) {
  Item item;
  item.t = t;
  item.camera = true;
  item.pose = pose;
  insert(std::move(item));
}

void OdometryEstimator::insert(Item item) {
  if (!items_.empty() && item.t < base_.t) {
    return;  // older than the history: too late to use
  }
  // Time order; at equal times the counters first (the camera pose then sees their motion).
  const auto after = std::upper_bound(items_.begin(), items_.end(), item, [](const Item& a, const Item& b) {
    return a.t < b.t || (a.t == b.t && !a.camera && b.camera);
  });
  std::size_t index = static_cast<std::size_t>(after - items_.begin());
  const bool counters = !item.camera;
  items_.insert(after, std::move(item));
  std::size_t start = index;
  if (counters) {
    // The camera poses since the previous counters were predicted towards these: again.
    while (start > 0 && items_[start - 1].camera) {
      --start;
    }
  }
  dirty_ = std::min(dirty_, start);
}

void OdometryEstimator::process() {
  if (dirty_ < items_.size()) {
    for (std::size_t i = dirty_; i < items_.size(); ++i) {
      State& s = items_[i].after;  // the state before, then this item applied to it, in place
      s = i == 0 ? base_ : items_[i - 1].after;
      apply(s, items_[i], i);
    }
    last_nis_ = items_.back().after.nis;
  }
  // Fold what is older than the history into the base state (keep the newest item), in batches
  // of a quarter of the history so that the contiguous list moves rarely.
  const Timestamp newest = items_.empty() ? Timestamp{0} : items_.back().t;
  const Timestamp horizon = newest - fromSeconds(config_.history_s);
  if (!items_.empty() && items_.front().t < horizon - fromSeconds(0.25 * config_.history_s)) {
    std::size_t drop = 0;
    while (drop + 1 < items_.size() && items_[drop].t < horizon) {
      ++drop;
    }
    if (drop > 0) {
      base_ = items_[drop - 1].after;
      items_.erase(items_.begin(), items_.begin() + static_cast<std::ptrdiff_t>(drop));
    }
  }
  dirty_ = items_.size();
}

std::pair<double, double> OdometryEstimator::countersFrom(const State& s, Timestamp t, std::size_t from,
                                                          bool& extrapolated) const {
  extrapolated = false;
  for (std::size_t j = from; j < items_.size(); ++j) {
    const Item& next = items_[j];
    if (next.camera || next.t < t) {
      continue;
    }
    const double span = seconds(next.t - s.t);
    const double f = span > 0.0 ? std::clamp(seconds(t - s.t) / span, 0.0, 1.0) : 1.0;
    return {s.left + f * (next.left - s.left), s.right + f * (next.right - s.right)};
  }
  // No counters after t yet: extrapolate at the last rate, for a bounded time.
  const double since = seconds(t - s.last_counters);
  const double done = seconds(s.t - s.last_counters);
  const double dt = std::max(0.0, std::min(since, config_.max_extrapolation_s) - done);
  extrapolated = dt > 0.0;
  return {s.left + s.left_rate * dt, s.right + s.right_rate * dt};
}

void OdometryEstimator::apply(State& s, const Item& item, std::size_t index) const {
  if (!item.camera) {
    const double dt = seconds(item.t - s.last_counters);
    const double max_steps = 1.2 * config_.geometry.max_speed_steps_s * std::max(dt, 0.0) + 20.0;
    const bool continuous = s.counters_known && std::abs(item.left - s.sample_left) <= max_steps &&
                            std::abs(item.right - s.sample_right) <= max_steps;
    if (s.initialised && continuous) {
      move(s, item.t, item.left, item.right, false);
    } else if (s.initialised) {
      // A discontinuity (restarted totals): no motion known; count from the new totals.
      propagate(s);
      s.cov_left = item.left;
      s.cov_right = item.right;
    }
    s.left_rate = continuous && dt > 0.0 ? (item.left - s.sample_left) / dt : 0.0;
    s.right_rate = continuous && dt > 0.0 ? (item.right - s.sample_right) / dt : 0.0;
    s.t = std::max(s.t, item.t);
    s.left = s.sample_left = item.left;
    s.right = s.sample_right = item.right;
    if (!s.counters_known) {
      s.cov_left = item.left;
      s.cov_right = item.right;
    }
    s.counters_known = true;
    s.last_counters = item.t;
    return;
  }
  if (!s.initialised) {
    s.initialised = true;
    s.x << item.pose.x_m, item.pose.y_m, item.pose.theta_rad, 1.0, 1.0;
    s.P.setZero();
    s.P(0, 0) = s.P(1, 1) = config_.camera_std_m * config_.camera_std_m;
    s.P(2, 2) = config_.camera_heading_std_rad * config_.camera_heading_std_rad;
    s.P(3, 3) = s.P(4, 4) = config_.scale_std * config_.scale_std;
    if (s.counters_known) {
      bool extrapolated = false;
      const auto [l, r] = countersFrom(s, item.t, index + 1, extrapolated);
      s.left = l;
      s.right = r;
    }
    s.t = item.t;
    s.last_camera = item.t;
    s.cov_t = item.t;
    s.cov_theta = item.pose.theta_rad;
    s.cov_left = s.left;
    s.cov_right = s.right;
    s.extra_left = s.extra_right = 0.0;
    return;
  }
  if (s.counters_known) {
    bool extrapolated = false;
    const auto [l, r] = countersFrom(s, item.t, index + 1, extrapolated);
    move(s, item.t, l, r, extrapolated);
  } else {
    s.t = std::max(s.t, item.t);
  }
  propagate(s);
  correct(s, item.pose);
  s.last_camera = item.t;
}

void OdometryEstimator::move(State& s, Timestamp t, double left, double right, bool extrapolated) const {
  const EpuckGeometry& g = config_.geometry;
  const double m = kPi * g.wheel_diameter_m / g.steps_per_revolution;
  const double steps_l = left - s.left;
  const double steps_r = right - s.right;
  const double dl = s.x(3) * m * steps_l;
  const double dr = s.x(4) * m * steps_r;
  const double ds = 0.5 * (dl + dr);
  const double dth = (dr - dl) / g.axle_m;
  // The exact arc: its chord is ds * sin(dth / 2) / (dth / 2), along the mean heading.
  const double half = 0.5 * dth;
  // sin(h) / h by its series below 0.05 rad (exact to rounding there: the next term is h^8 / 9!).
  const double h2 = half * half;
  const double sinc =
      std::abs(half) < 0.05 ? 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0)) : std::sin(half) / half;
  const double chord = ds * sinc;
  const double phi = s.x(2) + half;
  s.x(0) += chord * std::cos(phi);
  s.x(1) += chord * std::sin(phi);
  s.x(2) = wrapToPi(s.x(2) + dth);
  if (extrapolated) {
    s.extra_left += std::abs(steps_l);
    s.extra_right += std::abs(steps_r);
  }
  s.t = std::max(s.t, t);
  s.left = left;
  s.right = right;
}

void OdometryEstimator::propagate(State& s) const {
  // One linearisation over the motion since the covariance was last brought up to date (a frame
  // period or so: the arc from the heading then, with the steps counted since).
  const double dt = std::max(0.0, seconds(s.t - s.cov_t));
  const EpuckGeometry& g = config_.geometry;
  const double m = kPi * g.wheel_diameter_m / g.steps_per_revolution;
  const double b = g.axle_m;
  const double steps_l = s.left - s.cov_left;
  const double steps_r = s.right - s.cov_right;
  const double dl = s.x(3) * m * steps_l;
  const double dr = s.x(4) * m * steps_r;
  const double ds = 0.5 * (dl + dr);
  const double phi = s.cov_theta + 0.5 * (dr - dl) / b;
  const double c = std::cos(phi);
  const double sn = std::sin(phi);
  // d(x, y, theta) / d(dl, dr)
  Eigen::Matrix<double, 3, 2> G;
  G << 0.5 * c + ds * sn / (2.0 * b), 0.5 * c - ds * sn / (2.0 * b),  //
      0.5 * sn - ds * c / (2.0 * b), 0.5 * sn + ds * c / (2.0 * b),   //
      -1.0 / b, 1.0 / b;
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  A(0, 2) = -ds * sn;
  A(1, 2) = ds * c;
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = G.col(0) * (m * steps_l);
  B.col(1) = G.col(1) * (m * steps_r);
  // Wheel travel noise (more while slipping or extrapolating), then the random walks.
  const double k = config_.wheel_noise_m * (slipping_ ? 400.0 : 1.0);
  const double extra_l = s.x(3) * m * s.extra_left;
  const double extra_r = s.x(4) * m * s.extra_right;
  Eigen::Matrix2d Qu = Eigen::Matrix2d::Zero();
  Qu(0, 0) = k * std::abs(dl) + 0.25 * extra_l * extra_l;
  Qu(1, 1) = k * std::abs(dr) + 0.25 * extra_r * extra_r;
  // F P F' with F = [A B; 0 I] (the scale factors do not move), by blocks.
  const Eigen::Matrix<double, 3, 2> P12 = A * s.P.block<3, 2>(0, 3) + B * s.P.block<2, 2>(3, 3);
  const Eigen::Matrix3d P11 = (A * s.P.block<3, 3>(0, 0) + B * s.P.block<2, 3>(3, 0)) * A.transpose() +
                              P12 * B.transpose() + G * Qu * G.transpose();
  s.P.block<3, 3>(0, 0) = P11;
  s.P.block<3, 2>(0, 3) = P12;
  s.P.block<2, 3>(3, 0) = P12.transpose();
  const double walk_p = config_.pose_walk_m_sqrt_s * config_.pose_walk_m_sqrt_s * dt;
  s.P(0, 0) += walk_p;
  s.P(1, 1) += walk_p;
  s.P(2, 2) += config_.heading_walk_rad_sqrt_s * config_.heading_walk_rad_sqrt_s * dt;
  s.P(3, 3) += config_.scale_walk_1_sqrt_s * config_.scale_walk_1_sqrt_s * dt;
  s.P(4, 4) += config_.scale_walk_1_sqrt_s * config_.scale_walk_1_sqrt_s * dt;
  s.cov_t = s.t;
  s.cov_theta = s.x(2);
  s.cov_left = s.left;
  s.cov_right = s.right;
  s.extra_left = s.extra_right = 0.0;
}

void OdometryEstimator::correct(State& s, const Pose2D& z) const {
  Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
  R(0, 0) = R(1, 1) = config_.camera_std_m * config_.camera_std_m;
  R(2, 2) = config_.camera_heading_std_rad * config_.camera_heading_std_rad;
  const Eigen::Vector3d y(z.x_m - s.x(0), z.y_m - s.x(1), angleDifference(z.theta_rad, s.x(2)));
  const Eigen::Matrix3d S = s.P.block<3, 3>(0, 0) + R;
  const Eigen::Matrix3d S_inv = S.inverse();
  Eigen::Matrix<double, 5, 3> K = s.P.block<5, 3>(0, 0) * S_inv;
  if (slipping_) {
    K.row(3).setZero();  // the wheels are not to be believed: do not learn their size now
    K.row(4).setZero();
  }
  s.nis = y.dot(S_inv * y);
  s.x += K * y;
  s.x(2) = wrapToPi(s.x(2));
  if (slipping_) {
    // The gain is not the optimal one: the Joseph form keeps the covariance right for any gain.
    Eigen::Matrix<double, 5, 3> H_t = Eigen::Matrix<double, 5, 3>::Zero();
    H_t.block<3, 3>(0, 0).setIdentity();
    const Matrix IKH = Matrix::Identity() - K * H_t.transpose();
    s.P = IKH * s.P * IKH.transpose() + K * R * K.transpose();
  } else {
    s.P -= K * s.P.block<3, 5>(0, 0);  // (I - K H) P with the optimal gain
  }
  s.P = 0.5 * (s.P + s.P.transpose());
}

PoseEstimate OdometryEstimator::toEstimate(const State& s, const EstimatorConfig& config) {
  PoseEstimate e;
  e.pose = {s.x(0), s.x(1), s.x(2)};
  e.covariance = s.P.block<3, 3>(0, 0);
  // The larger eigenvalue of the symmetric 2 x 2 position covariance, in closed form.
  const double a = s.P(0, 0);
  const double b = 0.5 * (s.P(0, 1) + s.P(1, 0));
  const double c = s.P(1, 1);
  const double largest = 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  e.pos_std_m = std::sqrt(std::max(0.0, largest));
  const double m = kPi * config.geometry.wheel_diameter_m / config.geometry.steps_per_revolution;
  const double vl = s.x(3) * m * s.left_rate;
  const double vr = s.x(4) * m * s.right_rate;
  const double v = 0.5 * (vl + vr);
  e.twist = {v * std::cos(s.x(2)), v * std::sin(s.x(2)), (vr - vl) / config.geometry.axle_m};
  e.left_scale = s.x(3);
  e.right_scale = s.x(4);
  if (s.counters_known) {
    e.last_counters = s.last_counters;
  }
  e.last_camera = s.last_camera;
  return e;
}

std::optional<PoseEstimate> OdometryEstimator::estimateAt(Timestamp t) {
  process();
  // The newest item at or before t.
  const auto it = std::upper_bound(items_.begin(), items_.end(), t, [](Timestamp v, const Item& i) { return v < i.t; });
  const std::size_t index = static_cast<std::size_t>(it - items_.begin());
  State s = index == 0 ? base_ : items_[index - 1].after;
  if (!s.initialised) {
    return std::nullopt;
  }
  if (s.counters_known && t > s.t) {
    bool extrapolated = false;
    const auto [l, r] = countersFrom(s, t, index, extrapolated);
    move(s, t, l, r, extrapolated);
  } else if (t > s.t) {
    s.t = t;
  }
  if (s.cov_t != s.t) {
    propagate(s);  // (right after a camera correction at t it is up to date)
  }
  return toEstimate(s, config_);
}

std::optional<std::pair<double, double>> OdometryEstimator::countersAt(Timestamp t) const {
  // The first item after t, then the counters on either side of it.
  const auto first_after =
      std::upper_bound(items_.begin(), items_.end(), t, [](Timestamp v, const Item& i) { return v < i.t; });
  auto after = first_after;
  while (after != items_.end() && after->camera) {
    ++after;
  }
  auto before = first_after;
  const Item* b = nullptr;
  while (before != items_.begin()) {
    --before;
    if (!before->camera) {
      b = &*before;
      break;
    }
  }
  if (b == nullptr) {
    return std::nullopt;
  }
  if (after == items_.end()) {
    return b->t == t ? std::make_optional(std::make_pair(b->left, b->right)) : std::nullopt;
  }
  const double f = seconds(t - b->t) / seconds(after->t - b->t);
  return std::make_pair(b->left + f * (after->left - b->left), b->right + f * (after->right - b->right));
}

}  // namespace morepucks::app
