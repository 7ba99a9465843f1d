// SPDX-License-Identifier: GPL-3.0-or-later
// One robot's pose estimator (see odometry_estimator.hpp): the differential drive's motion model
// from the step counters, the camera correction, and the time-ordered history that lets a late
// measurement correct the past.
#include "morepucks/app/odometry_estimator.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

#include "small_turns.hpp"

namespace morepucks::app {

namespace {

using small_turns::cosSin;
using small_turns::kPi;
using small_turns::turn;
using small_turns::wrapped;

double seconds(Timestamp d) {
  return static_cast<double>(d.count()) * 1e-9;  // (a product: the quotient costs more, per robot per reading)
}

/// The first item of [first, last) for which `before` is false (`before` true for a prefix), looked
/// for from the end: the instants the estimator asks about are nearly always among its newest
/// items, and a few steps back touch less memory than a binary search over the whole history.
template <class It, class Before>
It firstNotBefore(It first, It last, Before before) {
  It it = last;
  for (int k = 0; k < 8 && it != first; ++k, --it) {
    if (before(*std::prev(it))) {
      return it;
    }
  }
  return std::partition_point(first, it, before);
}

}  // namespace

OdometryEstimator::OdometryEstimator(const EstimatorConfig& config)
    : config_(config),
      history_(fromSeconds(config.history_s)),
      batch_(fromSeconds(config.history_s)),
      metres_per_step_(config.geometry.metresPerStep()),
      per_axle_(1.0 / config.geometry.axle_m) {}

void OdometryEstimator::setSlipping(bool slipping) {
  slipping_ = slipping;
}

void OdometryEstimator::addCounters(Timestamp t, std::int64_t left_steps, std::int64_t right_steps) {
  have_counters_ = true;
  if (t <= base_t_) {
    return;  // older than the history: too late to use
  }
  const Counter c{t, static_cast<double>(left_steps), static_cast<double>(right_steps)};
  const auto at = !counters_.empty() && counters_.back().t <= t
                      ? counters_.end()  // the usual case: the newest counters
                      : std::upper_bound(counters_.begin(), counters_.end(), t,
                                         [](Timestamp v, const Counter& k) { return v < k.t; });
  // The frames since the counters before these were predicted towards the ones after: again.
  const Timestamp from = at == counters_.begin() ? base_t_ : std::prev(at)->t;
  counters_.insert(at, c);
  stale_ = std::min(stale_, from);
  fold_due_ = std::min(fold_due_, t + history_ + batch_);
}

void OdometryEstimator::addCamera(Timestamp t, const Pose2D& pose) {
  if (t < base_t_) {
    return;
  }
  const auto at =
      !frames_.empty() && frames_.back().t <= t
          ? frames_.end()
          : std::upper_bound(frames_.begin(), frames_.end(), t, [](Timestamp v, const Frame& f) { return v < f.t; });
  if (at == frames_.end()) {
    frames_.emplace_back();  // the usual case: the newest frame
    frames_.back().t = t;
    frames_.back().pose = pose;
  } else {
    frames_.insert(at, Frame{t, pose, State{}});
  }
  stale_ = std::min(stale_, t);
  fold_due_ = std::min(fold_due_, t + history_ + batch_);
}

void OdometryEstimator::process() {
  if (stale_ != Timestamp::max()) {
    auto f = firstNotBefore(frames_.begin(), frames_.end(), [this](const Frame& frame) { return frame.t < stale_; });
    const bool from_base = f == frames_.begin();
    const State* before = from_base ? &base_ : &std::prev(f)->after;
    const Timestamp done = from_base ? base_t_ : std::prev(f)->t;
    auto c = firstNotBefore(counters_.cbegin(), counters_.cend(), [done](const Counter& k) { return k.t <= done; });
    for (; f != frames_.end(); ++f) {
      State& s = f->after;  // the state before, then the counters since and the frame applied in place
      s = *before;
      for (; c != counters_.cend() && c->t <= f->t; ++c) {
        applyCounter(s, *c);
      }
      applyCamera(s, f->t, f->pose, c);
      before = &s;
    }
    if (!frames_.empty()) {
      last_nis_ = frames_.back().after.nis;
    }
    stale_ = Timestamp::max();
  }
  fold();
}

void OdometryEstimator::fold() {
  // What is older than the history goes into the base state, in batches of a history's length
  // so that the contiguous lists move rarely; the newest counters stay.
  const Timestamp newest = std::max(frames_.empty() ? base_t_ : frames_.back().t,  //
                                    counters_.empty() ? base_t_ : counters_.back().t);
  if (newest < fold_due_) {
    return;  // (without reading the oldest items: they are cold in the cache)
  }
  const Timestamp horizon = newest - history_;
  std::size_t frames = 0;
  while (frames < frames_.size() && frames_[frames].t < horizon) {
    ++frames;
  }
  std::size_t counters = 0;
  if (frames > 0) {
    base_ = frames_[frames - 1].after;
    base_t_ = frames_[frames - 1].t;
    while (counters < counters_.size() && counters_[counters].t <= base_t_) {
      ++counters;
    }
    frames_.erase(frames_.begin(), frames_.begin() + static_cast<std::ptrdiff_t>(frames));
  }
  // Counters older than the history with no frame before them (the robot unseen) are applied.
  while (counters + 1 < counters_.size() && counters_[counters].t < horizon &&
         (frames_.empty() || counters_[counters].t < frames_.front().t)) {
    applyCounter(base_, counters_[counters]);
    base_t_ = counters_[counters].t;
    ++counters;
  }
  counters_.erase(counters_.begin(), counters_.begin() + static_cast<std::ptrdiff_t>(counters));
  const Timestamp oldest = std::min(frames_.empty() ? Timestamp::max() : frames_.front().t,
                                    counters_.empty() ? Timestamp::max() : counters_.front().t);
  fold_due_ = oldest == Timestamp::max() ? Timestamp::max() : oldest + history_ + batch_;
}

std::pair<double, double> OdometryEstimator::countersFrom(const State& s, Timestamp t, CounterIt next,
                                                          bool& extrapolated) const {
  extrapolated = false;
  if (next != counters_.cend()) {
    const double span = seconds(next->t - s.t);
    const double f = span > 0.0 ? std::clamp(seconds(t - s.t) / span, 0.0, 1.0) : 1.0;
    return {s.left + f * (next->left - s.left), s.right + f * (next->right - s.right)};
  }
  // No counters after t yet: extrapolate at the last rate, for a bounded time.
  const double since = seconds(t - s.last_counters);
  const double done = seconds(s.t - s.last_counters);
  const double dt = std::max(0.0, std::min(since, config_.max_extrapolation_s) - done);
  extrapolated = dt > 0.0;
  return {s.left + s.left_rate * dt, s.right + s.right_rate * dt};
}

void OdometryEstimator::applyCounter(State& s, const Counter& c) const {
  const double dt = seconds(c.t - s.last_counters);
  const double max_steps = 1.2 * config_.geometry.max_speed_steps_s * std::max(dt, 0.0) + 20.0;
  const bool continuous = s.counters_known && std::abs(c.left - s.sample_left) <= max_steps &&
                          std::abs(c.right - s.sample_right) <= max_steps;
  if (s.initialised && continuous) {
    move(s, c.t, c.left, c.right, false);
  } else if (s.initialised) {
    // A discontinuity (restarted totals): no motion known; count from the new totals.
    propagate(s);
    s.cov_left = c.left;
    s.cov_right = c.right;
  }
  s.left_rate = continuous && dt > 0.0 ? (c.left - s.sample_left) / dt : 0.0;
  s.right_rate = continuous && dt > 0.0 ? (c.right - s.sample_right) / dt : 0.0;
  s.t = std::max(s.t, c.t);
  s.left = s.sample_left = c.left;
  s.right = s.sample_right = c.right;
  if (!s.counters_known) {
    s.cov_left = c.left;
    s.cov_right = c.right;
  }
  s.counters_known = true;
  s.last_counters = c.t;
}

void OdometryEstimator::applyCamera(State& s, Timestamp t, const Pose2D& pose, CounterIt next) const {
  if (!s.initialised) {
    s.initialised = true;
    s.x << pose.x_m, pose.y_m, pose.theta_rad, 1.0, 1.0;
    s.cos_theta = std::cos(pose.theta_rad);
    s.sin_theta = std::sin(pose.theta_rad);
    s.P.setZero();
    s.P(0, 0) = s.P(1, 1) = config_.camera_std_m * config_.camera_std_m;
    s.P(2, 2) = config_.camera_heading_std_rad * config_.camera_heading_std_rad;
    s.P(3, 3) = s.P(4, 4) = config_.scale_std * config_.scale_std;
    if (s.counters_known) {
      bool extrapolated = false;
      const auto [l, r] = countersFrom(s, t, next, extrapolated);
      s.left = l;
      s.right = r;
    }
    s.t = t;
    s.last_camera = t;
    s.cov_t = t;
    s.cov_theta = pose.theta_rad;
    s.cov_left = s.left;
    s.cov_right = s.right;
    s.extra_left = s.extra_right = 0.0;
    return;
  }
  if (s.counters_known) {
    bool extrapolated = false;
    const auto [l, r] = countersFrom(s, t, next, extrapolated);
    move(s, t, l, r, extrapolated);
  } else {
    s.t = std::max(s.t, t);
  }
  propagate(s);
  correct(s, pose);
  s.last_camera = t;
}

void OdometryEstimator::move(State& s, Timestamp t, double left, double right, bool extrapolated) const {
  const double m = metres_per_step_;
  const double steps_l = left - s.left;
  const double steps_r = right - s.right;
  const double dl = s.x(3) * m * steps_l;
  const double dr = s.x(4) * m * steps_r;
  const double ds = 0.5 * (dl + dr);
  const double dth = (dr - dl) * per_axle_;
  // The exact arc: its chord is ds * sin(dth / 2) / (dth / 2), along the mean heading.
  const double half = 0.5 * dth;
  const auto [ch, sh] = cosSin(half);
  // sin(h) / h by its series below 0.05 rad (exact to rounding there: the next term is h^8 / 9!).
  const double h2 = half * half;
  const double sinc = std::abs(half) < 0.05
                          ? 1.0 - h2 * (1.0 / 6.0) * (1.0 - h2 * (1.0 / 20.0) * (1.0 - h2 * (1.0 / 42.0)))
                          : sh / half;
  const double chord = ds * sinc;
  const double c_phi = s.cos_theta * ch - s.sin_theta * sh;  // the mean heading
  const double s_phi = s.sin_theta * ch + s.cos_theta * sh;
  s.x(0) += chord * c_phi;
  s.x(1) += chord * s_phi;
  s.x(2) = wrapped(s.x(2) + dth);
  s.cos_theta = c_phi * ch - s_phi * sh;
  s.sin_theta = s_phi * ch + c_phi * sh;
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
  const double m = metres_per_step_;
  const double per_b = per_axle_;
  const double steps_l = s.left - s.cov_left;
  const double steps_r = s.right - s.cov_right;
  const double dl = s.x(3) * m * steps_l;
  const double dr = s.x(4) * m * steps_r;
  const double ds = 0.5 * (dl + dr);
  // The mean heading of the motion: the present one turned back by what it turned since cov_theta.
  double c = s.cos_theta;
  double sn = s.sin_theta;
  turn(c, sn, wrapped(s.cov_theta + 0.5 * (dr - dl) * per_b - s.x(2)));
  // d(x, y, theta) / d(dl, dr)
  const double h = 0.5 * ds * per_b;
  Eigen::Matrix<double, 3, 2> G;
  G << 0.5 * c + h * sn, 0.5 * c - h * sn,  //
      0.5 * sn - h * c, 0.5 * sn + h * c,   //
      -per_b, per_b;
  // The motion's Jacobian in the pose is the identity but for its heading column, a = d(x, y) / d(theta);
  // in the wheel scales B = G diag(m steps).
  const double a[3] = {-ds * sn, ds * c, 0.0};
  double B[3][2];
  for (int i = 0; i < 3; ++i) {
    B[i][0] = G(i, 0) * (m * steps_l);
    B[i][1] = G(i, 1) * (m * steps_r);
  }
  // Wheel travel noise (more while slipping or extrapolating), then the random walks.
  const double k = config_.wheel_noise_m * (slipping_ ? 400.0 : 1.0);
  const double extra_l = s.x(3) * m * s.extra_left;
  const double extra_r = s.x(4) * m * s.extra_right;
  const double q_l = k * std::abs(dl) + 0.25 * extra_l * extra_l;
  const double q_r = k * std::abs(dr) + 0.25 * extra_r * extra_r;
  // F P F' with F = [A B; 0 I] (the scale factors do not move), by blocks, with A = I + a e2':
  // P12 = A Pps + B Pss, T = A Ppp + B Psp, P11 = T A' + P12 B' + G Q G'.
  Matrix& P = s.P;
  double P12[3][2];
  double T[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 2; ++j) {
      P12[i][j] = P(i, 3 + j) + a[i] * P(2, 3 + j) + B[i][0] * P(3, 3 + j) + B[i][1] * P(4, 3 + j);
    }
    for (int j = 0; j < 3; ++j) {
      T[i][j] = P(i, j) + a[i] * P(2, j) + B[i][0] * P(3, j) + B[i][1] * P(4, j);
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      const double v = T[i][j] + T[i][2] * a[j] + P12[i][0] * B[j][0] + P12[i][1] * B[j][1] + q_l * G(i, 0) * G(j, 0) +
                       q_r * G(i, 1) * G(j, 1);
      P(i, j) = v;
      P(j, i) = v;
    }
    for (int j = 0; j < 2; ++j) {
      P(i, 3 + j) = P12[i][j];
      P(3 + j, i) = P12[i][j];
    }
  }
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
  const double r_pos = config_.camera_std_m * config_.camera_std_m;
  const double r_heading = config_.camera_heading_std_rad * config_.camera_heading_std_rad;
  const double y[3] = {z.x_m - s.x(0), z.y_m - s.x(1), wrapped(z.theta_rad - s.x(2))};
  Matrix& P = s.P;
  // S = P_pp + R, symmetric: its inverse by the adjugate.
  const double a = P(0, 0) + r_pos;
  const double b = P(0, 1);
  const double c = P(0, 2);
  const double d = P(1, 1) + r_pos;
  const double e = P(1, 2);
  const double f = P(2, 2) + r_heading;
  double S_inv[3][3] = {{d * f - e * e, c * e - b * f, b * e - c * d},
                        {c * e - b * f, a * f - c * c, b * c - a * e},
                        {b * e - c * d, b * c - a * e, a * d - b * b}};
  const double per_det = 1.0 / (a * S_inv[0][0] + b * S_inv[0][1] + c * S_inv[0][2]);
  for (auto& row : S_inv) {
    for (double& v : row) {
      v *= per_det;
    }
  }
  // The gain K = P H' S^-1 (H picks the pose); while slipping the scale rows are zero: the wheels
  // are not to be believed, their size is not learnt now.
  const int learnt = slipping_ ? 3 : 5;
  Eigen::Matrix<double, 5, 3> K = Eigen::Matrix<double, 5, 3>::Zero();
  for (int i = 0; i < learnt; ++i) {
    for (int j = 0; j < 3; ++j) {
      K(i, j) = P(i, 0) * S_inv[0][j] + P(i, 1) * S_inv[1][j] + P(i, 2) * S_inv[2][j];
    }
  }
  s.nis = 0.0;
  for (int i = 0; i < 3; ++i) {
    s.nis += y[i] * (S_inv[i][0] * y[0] + S_inv[i][1] * y[1] + S_inv[i][2] * y[2]);
  }
  for (int i = 0; i < 5; ++i) {
    s.x(i) += K(i, 0) * y[0] + K(i, 1) * y[1] + K(i, 2) * y[2];
  }
  s.x(2) = wrapped(s.x(2));
  turn(s.cos_theta, s.sin_theta, K(2, 0) * y[0] + K(2, 1) * y[1] + K(2, 2) * y[2]);
  if (slipping_) {
    // The gain is not the optimal one: the Joseph form keeps the covariance right for any gain.
    Eigen::Matrix<double, 5, 3> H_t = Eigen::Matrix<double, 5, 3>::Zero();
    H_t.block<3, 3>(0, 0).setIdentity();
    Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
    R(0, 0) = R(1, 1) = r_pos;
    R(2, 2) = r_heading;
    const Matrix IKH = Matrix::Identity() - K * H_t.transpose();
    P = IKH * P * IKH.transpose() + K * R * K.transpose();
    P = 0.5 * (P + P.transpose());
    return;
  }
  // (I - K H) P with the optimal gain: symmetric, so its upper triangle, mirrored.
  double top[3][5];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 5; ++j) {
      top[i][j] = P(i, j);
    }
  }
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i <= j; ++i) {
      const double v = P(i, j) - (K(i, 0) * top[0][j] + K(i, 1) * top[1][j] + K(i, 2) * top[2][j]);
      P(i, j) = v;
      P(j, i) = v;
    }
  }
}

PoseEstimate OdometryEstimator::toEstimate(const State& s, const EstimatorConfig& config) {
  PoseEstimate e;
  e.pose = {s.x(0), s.x(1), s.x(2)};
  e.cos_theta = s.cos_theta;
  e.sin_theta = s.sin_theta;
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
  e.twist = {v * s.cos_theta, v * s.sin_theta, (vr - vl) / config.geometry.axle_m};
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
  // From the newest frame at or before t, with the counters since up to t.
  const auto f = firstNotBefore(frames_.begin(), frames_.end(), [t](const Frame& k) { return k.t <= t; });
  const bool from_base = f == frames_.begin();
  const State& from = from_base ? base_ : std::prev(f)->after;
  const Timestamp done = from_base ? base_t_ : std::prev(f)->t;
  auto c = firstNotBefore(counters_.cbegin(), counters_.cend(), [done](const Counter& k) { return k.t <= done; });
  const bool moves = t > from.t || (c != counters_.cend() && c->t <= t);
  if (!moves && from.cov_t == from.t) {
    return from.initialised ? std::make_optional(toEstimate(from, config_)) : std::nullopt;  // right at a frame
  }
  State s = from;
  for (; c != counters_.cend() && c->t <= t; ++c) {
    applyCounter(s, *c);
  }
  if (!s.initialised) {
    return std::nullopt;
  }
  if (s.counters_known && t > s.t) {
    bool extrapolated = false;
    const auto [l, r] = countersFrom(s, t, c, extrapolated);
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
  // The counters on either side of t.
  const auto after = firstNotBefore(counters_.begin(), counters_.end(), [t](const Counter& c) { return c.t <= t; });
  if (after == counters_.begin()) {
    return std::nullopt;
  }
  const Counter& b = *std::prev(after);
  if (after == counters_.end()) {
    return b.t == t ? std::make_optional(std::make_pair(b.left, b.right)) : std::nullopt;
  }
  const double f = seconds(t - b.t) / seconds(after->t - b.t);
  return std::make_pair(b.left + f * (after->left - b.left), b.right + f * (after->right - b.right));
}

}  // namespace morepucks::app
