// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/hal/intrin.hpp>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {
double scaleAtHeight(const VisionConfig& c, double floor_px_per_m) {
  return floor_px_per_m * c.camera.height_m / (c.camera.height_m - c.marker.height_m);
}

/// Bounding box of the samples with lo <= sample <= hi (both axes); empty when there are none.
/// Four samples at a time.
cv::Rect sampleBox(const std::vector<cv::Point>& samples, cv::Point lo, cv::Point hi) {
  static_assert(sizeof(cv::Point) == 2 * sizeof(int), "cv::Point is two ints");
  const int* xy = reinterpret_cast<const int*>(samples.data());
  const std::size_t n = samples.size();
  constexpr int kBig = std::numeric_limits<int>::max();
  const cv::v_int32x4 vlx = cv::v_setall_s32(lo.x), vly = cv::v_setall_s32(lo.y);
  const cv::v_int32x4 vhx = cv::v_setall_s32(hi.x), vhy = cv::v_setall_s32(hi.y);
  const cv::v_int32x4 big = cv::v_setall_s32(kBig), small = cv::v_setall_s32(-kBig);
  cv::v_int32x4 x0 = big, y0 = big, x1 = small, y1 = small;
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    cv::v_int32x4 x, y;
    cv::v_load_deinterleave(xy + 2 * i, x, y);
    const cv::v_int32x4 in = (x >= vlx) & (x <= vhx) & (y >= vly) & (y <= vhy);
    x0 = cv::v_min(x0, cv::v_select(in, x, big));
    y0 = cv::v_min(y0, cv::v_select(in, y, big));
    x1 = cv::v_max(x1, cv::v_select(in, x, small));
    y1 = cv::v_max(y1, cv::v_select(in, y, small));
  }
  int bx0 = cv::v_reduce_min(x0), by0 = cv::v_reduce_min(y0), bx1 = cv::v_reduce_max(x1), by1 = cv::v_reduce_max(y1);
  for (; i < n; ++i) {
    const cv::Point& q = samples[i];
    if (q.x < lo.x || q.x > hi.x || q.y < lo.y || q.y > hi.y) continue;
    bx0 = std::min(bx0, q.x);
    by0 = std::min(by0, q.y);
    bx1 = std::max(bx1, q.x);
    by1 = std::max(by1, q.y);
  }
  return bx1 < bx0 ? cv::Rect() : cv::Rect(bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1);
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

bool Tracker::tryBlob(const cv::Mat& bgr, std::size_t i, const ColorBlob& blob, Timestamp stamp, TrackedRobot& out) {
  // The colour filter's samples of this robot near the blob bound the marker to within the sampling
  // step; the localizer then analyses only that box (plus a margin for blur and unsampled edges). A
  // compact blob comes with the box of all its samples, which all lie within the ROI's half side.
  const cv::Point2d center = blob.center_px;
  const double half = localizer_.roiHalfPx();
  const cv::Rect box =
      !blob.box_px.empty() && kBlobRadiusPerSide * config_.marker.side_m * image_px_per_m_ < half
          ? blob.box_px
          : sampleBox(scan_.samples(i),
                      {static_cast<int>(std::ceil(center.x - half)), static_cast<int>(std::ceil(center.y - half))},
                      {static_cast<int>(std::floor(center.x + half)), static_cast<int>(std::floor(center.y + half))});
  constexpr int kMargin = 3;  // sampling step 2, plus blur
  const cv::Rect bounds =
      box.empty() ? cv::Rect()
                  : cv::Rect(box.x - kMargin, box.y - kMargin, box.width + 2 * kMargin, box.height + 2 * kMargin);
  out.roi_px = bounds.empty() ? cv::Rect(static_cast<int>(std::floor(center.x - half)),
                                         static_cast<int>(std::floor(center.y - half)), static_cast<int>(2 * half) + 1,
                                         static_cast<int>(2 * half) + 1)
                              : bounds;
  out.roi_px &= cv::Rect(0, 0, bgr.cols, bgr.rows);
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
    const ColorBlob blob =
        meanShiftBlob(scan_.samples(i), cv::Point2d(s.last_px.x, s.last_px.y), kBlobRadiusPerSide * side_px);
    if (blob.count >= min_samples && blob.count <= 2.0 * expected_samples &&
        tryBlob(bgr, i, blob, stamp, result.robots[i])) {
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
      std::vector<ColorBlob>& blobs = blobs_;
      findBlobs(scan_.samples(i), bgr.size(), side_px, min_samples, 4, blobs);
      const State& s = states_[i];
      if (s.has_track) {
        std::stable_sort(blobs.begin(), blobs.end(), [&](const ColorBlob& a, const ColorBlob& b) {
          return std::hypot(a.center_px.x - s.last_px.x, a.center_px.y - s.last_px.y) <
                 std::hypot(b.center_px.x - s.last_px.x, b.center_px.y - s.last_px.y);
        });
      }
      for (const auto& blob : blobs) {
        if (blob.count > 2.0 * expected_samples) continue;
        if (tryBlob(bgr, i, blob, stamp, result.robots[i])) {
          pending[i] = false;
          break;
        }
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (pending[i]) ++states_[i].lost_frames;
  }
  last_stamp_ = result.stamp;
  last_sequence_ = result.sequence;
  for (std::size_t i = 0; i < n; ++i) states_[i].visible = result.robots[i].visible;
  return result;
}

WorldSnapshot Tracker::snapshot() const {
  WorldSnapshot snap;
  snap.stamp = last_stamp_;
  snap.sequence = last_sequence_;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    const State& s = states_[i];
    RobotObservation o;
    o.id = config_.robots[i].id;
    o.visible = s.visible;
    if (s.has_track) {
      o.pose = s.last_pose;
      o.age_s = toSeconds(last_stamp_ - s.last_seen);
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
