// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {
double scaleAtHeight(const VisionConfig& c, double floor_px_per_m) {
  return floor_px_per_m * c.camera.height_m / (c.camera.height_m - c.marker.height_m);
}
}  // namespace

Tracker::Tracker(VisionConfig config)
    : config_(std::move(config)),
      calibration_(config_),
      classifier_(config_.robots, config_.tracking),
      image_px_per_m_(scaleAtHeight(config_, calibration_.pixelsPerMetre())),
      localizer_(config_, classifier_, image_px_per_m_),
      scan_(config_.robots.size()),
      states_(config_.robots.size()) {}

void Tracker::reset() {
  for (auto& s : states_) s = State{};
}

bool Tracker::tryBlob(const cv::Mat& bgr, std::size_t i, cv::Point2d center, Timestamp stamp, TrackedRobot& out) {
  // The colour filter's samples of this robot near the blob bound the marker to within the sampling
  // step; the localizer then analyses only that box (plus a margin for blur and unsampled edges).
  const double half = localizer_.roiHalfPx();
  int x0 = bgr.cols, y0 = bgr.rows, x1 = -1, y1 = -1;
  for (const auto& q : scan_.samples(i)) {
    if (std::abs(q.x - center.x) > half || std::abs(q.y - center.y) > half) continue;
    x0 = std::min(x0, q.x);
    y0 = std::min(y0, q.y);
    x1 = std::max(x1, q.x);
    y1 = std::max(y1, q.y);
  }
  constexpr int kMargin = 3;  // sampling step 2, plus blur
  const cv::Rect bounds =
      x1 < 0 ? cv::Rect() : cv::Rect(x0 - kMargin, y0 - kMargin, x1 - x0 + 1 + 2 * kMargin, y1 - y0 + 1 + 2 * kMargin);
  const MarkerMeasurement m = localizer_.measure(bgr, i, center, config_.tracking.localizer, bounds);
  if (!m.ok) {
    ++counters_.rejected_markers;
    out.reason = m.reject_reason;
    return false;
  }
  const Vec2 pos = calibration_.toArena(m.barycentre_px);
  const double theta = calibration_.headingToArena(m.barycentre_px, m.heading_px);
  State& s = states_[i];
  if (s.has_track) {
    const double dt = std::max(0.0, toSeconds(stamp - s.last_seen));
    const double allowed = config_.tracking.jump_margin_m + config_.tracking.max_speed_m_s * dt;
    if (distance(pos, s.last_pose.position()) > allowed) {
      ++counters_.rejected_jumps;
      out.reason = "implausible jump";
      return false;
    }
  }
  out.visible = true;
  out.reason.clear();
  out.pose = Pose2D{pos.x, pos.y, wrapToPi(theta)};
  out.image_px = m.barycentre_px;
  s.prev_pose = s.last_pose;
  s.prev_seen = s.last_seen;
  s.has_prev = s.has_track;
  s.has_track = true;
  s.last_px = m.barycentre_px;
  s.last_pose = out.pose;
  s.last_seen = stamp;
  s.lost_frames = 0;
  return true;
}

TrackResult Tracker::process(const cv::Mat& bgr, Timestamp stamp) {
  MOREPUCKS_THROW_UNLESS(bgr.type() == CV_8UC3, "the tracker needs 8-bit BGR frames");
  MOREPUCKS_THROW_UNLESS(bgr.cols == config_.camera.width_px && bgr.rows == config_.camera.height_px,
                         "frame size differs from the configured camera size");
  TrackResult result;
  result.stamp = stamp;
  result.sequence = counters_.frames++;
  const std::size_t n = config_.robots.size();
  result.robots.resize(n);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double side_px = config_.marker.side_m * image_px_per_m_;
  const double expected_samples =
      (side_px * side_px -
       0.5 * config_.marker.triangle_base_m * config_.marker.triangle_height_m * image_px_per_m_ * image_px_per_m_) /
      4.0;
  const int min_samples = std::max(3, static_cast<int>(0.3 * expected_samples));
  std::vector<bool> pending(n, true);

  for (std::size_t i = 0; i < n; ++i) {
    TrackedRobot& r = result.robots[i];
    r.id = config_.robots[i].id;
    r.pose = Pose2D{nan, nan, nan};
    r.reason = "not found";
  }

  // 1. Local search around the last position (cheap: a small window per robot).
  for (std::size_t i = 0; i < n; ++i) {
    const State& s = states_[i];
    if (!s.has_track || s.lost_frames > 0) continue;
    const double dt = std::max(1.0 / config_.camera.fps, toSeconds(stamp - s.last_seen));
    const double reach_px = std::min(4.0 * side_px, side_px + config_.tracking.max_speed_m_s * dt * image_px_per_m_);
    const int half = static_cast<int>(std::ceil(reach_px));
    const cv::Rect window(static_cast<int>(s.last_px.x) - half, static_cast<int>(s.last_px.y) - half, 2 * half + 1,
                          2 * half + 1);
    scan_.scanOne(classifier_, bgr, window, i);
    const ColorBlob blob = meanShiftBlob(scan_.samples(i), cv::Point2d(s.last_px.x, s.last_px.y), 0.75 * side_px);
    if (blob.count >= min_samples && blob.count <= 2.0 * expected_samples &&
        tryBlob(bgr, i, blob.center_px, stamp, result.robots[i])) {
      pending[i] = false;
    }
  }

  // 2. Full-frame fallback: one pass for all colours, then each pending robot takes the nearest valid
  //    candidate (or the densest one if it has never been seen).
  if (std::any_of(pending.begin(), pending.end(), [](bool p) { return p; })) {
    result.full_scan = true;
    ++counters_.full_scans;
    scan_.scanAll(classifier_, bgr, cv::Rect(0, 0, bgr.cols, bgr.rows));
    for (std::size_t i = 0; i < n; ++i) {
      if (!pending[i]) continue;
      auto blobs = findBlobs(scan_.samples(i), bgr.size(), side_px, min_samples, 4);
      const State& s = states_[i];
      if (s.has_track) {
        std::stable_sort(blobs.begin(), blobs.end(), [&](const ColorBlob& a, const ColorBlob& b) {
          return std::hypot(a.center_px.x - s.last_px.x, a.center_px.y - s.last_px.y) <
                 std::hypot(b.center_px.x - s.last_px.x, b.center_px.y - s.last_px.y);
        });
      }
      for (const auto& blob : blobs) {
        if (blob.count > 2.0 * expected_samples) continue;
        if (tryBlob(bgr, i, blob.center_px, stamp, result.robots[i])) {
          pending[i] = false;
          break;
        }
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (pending[i]) ++states_[i].lost_frames;
  }
  last_ = result;
  return result;
}

WorldSnapshot Tracker::snapshot() const {
  WorldSnapshot snap;
  snap.stamp = last_.stamp;
  snap.sequence = last_.sequence;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    const State& s = states_[i];
    RobotObservation o;
    o.id = config_.robots[i].id;
    o.visible = i < last_.robots.size() && last_.robots[i].visible;
    if (s.has_track) {
      o.pose = s.last_pose;
      o.age_s = toSeconds(last_.stamp - s.last_seen);
      if (s.has_prev) {
        const double dt = toSeconds(s.last_seen - s.prev_seen);
        if (dt > 0) {
          o.velocity = Twist2D{(s.last_pose.x_m - s.prev_pose.x_m) / dt, (s.last_pose.y_m - s.prev_pose.y_m) / dt,
                               angleDifference(s.last_pose.theta_rad, s.prev_pose.theta_rad) / dt};
        }
      }
    } else {
      o.age_s = std::numeric_limits<double>::infinity();
    }
    snap.robots.push_back(o);
  }
  return snap;
}

}  // namespace morepucks::vision
