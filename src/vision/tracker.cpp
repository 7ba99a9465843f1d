// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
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
      states_(config_.robots.size()) {
  side_px_ = config_.marker.side_m * image_px_per_m_;
  const double triangle_px =
      0.5 * config_.marker.triangle_base_m * config_.marker.triangle_height_m * image_px_per_m_ * image_px_per_m_;
  expected_samples_ = (side_px_ * side_px_ - triangle_px) / 4.0;
  min_samples_ = std::max(3, static_cast<int>(0.3 * expected_samples_));
}

void Tracker::reset() {
  for (auto& s : states_) s = State{};
  global_gain_ = 1.0;
  global_lighting_ = LightingMap();
}

Rgb Tracker::adaptedColor(std::size_t index) const {
  Rgb c = config_.robots[index].color.mean;
  for (double& v : c) v = std::min(255.0, v * states_[index].gain);
  return c;
}

cv::Rect Tracker::localizerBounds(std::size_t i, const ColorBlob& blob, const cv::Mat& bgr, TrackedRobot& out) const {
  // The colour filter's samples of this robot near the blob bound the marker to within the sampling
  // step; the localizer then analyses only that box (plus a margin for blur and unsampled edges). A
  // compact blob comes with the box of all its samples, which all lie within the ROI's half side.
  const cv::Point2d center = blob.center_px;
  const double half = localizer_.roiHalfPx();
  const cv::Rect box =
      !blob.box_px.empty() && kBlobRadiusPerSide * side_px_ < half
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
  return bounds;
}

double Tracker::continuousHeading(State& s, double theta, Timestamp stamp) {
  // A marker's axis is measured reliably, its sign (which end is the apex) less so on small or noisy
  // markers. A robot cannot turn by more than 2pi/3 within a fraction of a second, so a heading that
  // far from the previous one is turned by pi — unless that happens three times in a row (then the
  // earlier sign was the wrong one).
  constexpr double kFlip = 2.0 * 3.14159265358979323846 / 3.0;
  if (!s.has_track || toSeconds(stamp - s.last_seen) > 0.25) {
    s.sign_disagreements = 0;
    return theta;
  }
  if (std::abs(angleDifference(theta, s.heading_rad)) <= kFlip) {
    s.sign_disagreements = 0;
    return theta;
  }
  if (++s.sign_disagreements >= 3) {
    s.sign_disagreements = 0;
    return theta;
  }
  ++counters_.flips_corrected;
  return wrapToPi(theta + 3.14159265358979323846);
}

bool Tracker::tryBlob(const cv::Mat& bgr, std::size_t i, const ColorBlob& blob, Timestamp stamp, TrackedRobot& out) {
  State& s = states_[i];
  const cv::Rect bounds = localizerBounds(i, blob, bgr, out);
  const LightingMap& lighting = s.has_track ? s.lighting : global_lighting_;
  const MarkerMeasurement m = localizer_.measure(bgr, i, blob.center_px, config_.tracking.localizer, bounds, lighting);
  if (!m.ok) {
    ++counters_.rejected_markers;
    out.reason = m.reject_reason;
    return false;
  }
  const Vec2 pos = calibration_.toArena(m.barycentre_px);
  if (s.has_track) {
    const double dt = std::max(0.0, toSeconds(stamp - s.last_seen));
    const double allowed = config_.tracking.jump_margin_m + config_.tracking.max_speed_m_s * dt;
    if (distance(pos, s.last_pose.position()) > allowed) {
      ++counters_.rejected_jumps;
      out.reason = "implausible jump";
      return false;
    }
  }
  const double theta =
      continuousHeading(s, wrapToPi(calibration_.headingToArena(m.barycentre_px, m.heading_px)), stamp);
  out.visible = true;
  out.reason.clear();
  out.pose = Pose2D{pos.x, pos.y, theta};
  out.image_px = m.barycentre_px;
  s.prev_pose = s.last_pose;
  s.prev_seen = s.last_seen;
  s.has_prev = s.has_track;
  s.has_track = true;
  s.last_px = m.barycentre_px;
  s.last_pose = out.pose;
  s.last_seen = stamp;
  s.heading_rad = theta;
  s.lost_frames = 0;
  marker_rgb_[i] = m.marker_rgb;
  return true;
}

bool Tracker::trackLocally(const cv::Mat& bgr, std::size_t i, Timestamp stamp, TrackedRobot& out) {
  const State& s = states_[i];
  if (!s.has_track || s.lost_frames > 0) return false;
  const double dt = std::max(1.0 / config_.camera.fps, toSeconds(stamp - s.last_seen));
  const double reach_px = std::min(4.0 * side_px_, side_px_ + config_.tracking.max_speed_m_s * dt * image_px_per_m_);
  const int half = static_cast<int>(std::ceil(reach_px));
  const cv::Rect window(static_cast<int>(s.last_px.x) - half, static_cast<int>(s.last_px.y) - half, 2 * half + 1,
                        2 * half + 1);
  scan_.scanOne(classifier_, bgr, window, i, 2, s.lighting);
  const ColorBlob blob =
      meanShiftBlob(scan_.samples(i), cv::Point2d(s.last_px.x, s.last_px.y), kBlobRadiusPerSide * side_px_);
  return blob.count >= min_samples_ && blob.count <= 2.0 * expected_samples_ && tryBlob(bgr, i, blob, stamp, out);
}

void Tracker::searchFullFrame(const cv::Mat& bgr, Timestamp stamp, std::vector<bool>& pending, TrackResult& result) {
  // One pass for all colours, then each pending robot takes the nearest valid candidate (or the
  // densest one if it has never been seen).
  result.full_scan = true;
  ++counters_.full_scans;
  scan_.scanAll(classifier_, bgr, cv::Rect(0, 0, bgr.cols, bgr.rows), 2, global_lighting_);
  for (std::size_t i = 0; i < pending.size(); ++i) {
    if (!pending[i]) continue;
    std::vector<ColorBlob>& blobs = blobs_;
    findBlobs(scan_.samples(i), bgr.size(), side_px_, min_samples_, 4, blobs);
    const State& s = states_[i];
    if (s.has_track) {
      std::stable_sort(blobs.begin(), blobs.end(), [&](const ColorBlob& a, const ColorBlob& b) {
        return std::hypot(a.center_px.x - s.last_px.x, a.center_px.y - s.last_px.y) <
               std::hypot(b.center_px.x - s.last_px.x, b.center_px.y - s.last_px.y);
      });
    }
    for (const auto& blob : blobs) {
      if (blob.count > 2.0 * expected_samples_) continue;
      if (tryBlob(bgr, i, blob, stamp, result.robots[i])) {
        pending[i] = false;
        break;
      }
    }
  }
}

void Tracker::adaptLighting(std::size_t i, Timestamp stamp, TrackResult& result) {
  // The robot's lighting gain follows its own measured marker colour (least-squares gain against the
  // calibrated mean, weighted by the calibrated spread), smoothed and bounded; a gain beyond the
  // drift limit is an event (the light changed a lot: recalibrate).
  const double rate = config_.tracking.adapt_rate;
  State& s = states_[i];
  if (rate <= 0.0) return;
  const ColorModel& c = config_.robots[i].color;
  const Rgb& m = marker_rgb_[i];
  double num = 0, den = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    if (m[k] >= 250.0) continue;  // clipped channel
    const double w = 1.0 / std::max(9.0, c.std[k] * c.std[k]);
    num += m[k] * c.mean[k] * w;
    den += c.mean[k] * c.mean[k] * w;
  }
  if (!(den > 0)) return;
  constexpr double kMinGain = 0.25, kMaxGain = 4.0;
  const double measured = std::clamp(num / den, kMinGain, kMaxGain);
  const double gain = std::exp((1.0 - rate) * std::log(s.gain) + rate * std::log(measured));
  if (std::abs(gain / s.gain - 1.0) > 0.005) s.lighting = LightingMap(Rgb{gain, gain, gain});
  s.gain = gain;
  // Raised outside the limit, cleared only well inside it (four fifths of the limit): a gain that
  // settles at the limit, as after a drop of exactly that size, does not toggle every few frames.
  const double limit = 1.0 + config_.tracking.drift_limit;
  const double clear = 1.0 + 0.8 * config_.tracking.drift_limit;
  const bool outside = gain > limit || gain < 1.0 / limit;
  const bool inside = gain < clear && gain > 1.0 / clear;
  const bool drifted = s.drift_reported ? !inside : outside;
  if (drifted != s.drift_reported) {
    s.drift_reported = drifted;
    const auto& r = config_.robots[i];
    result.events.push_back(
        {stamp, r.id, drifted ? EventKind::colour_drift : EventKind::colour_drift_cleared,
         drifted ? fmt::format("robot {} ({}): its marker is {:.0f} % as bright as calibrated (limit {:.0f}-{:.0f} %); "
                               "recalibrate its colour under the current light",
                               r.id.value, r.name, 100.0 * gain, 100.0 / limit, 100.0 * limit)
                 : fmt::format("robot {} ({}): marker brightness back within the drift limit ({:.0f} %)", r.id.value,
                               r.name, 100.0 * gain)});
  }
}

void Tracker::updateGlobalLighting(const TrackResult& result) {
  // The light of the whole arena: the median gain of the robots seen in this frame. Robots not being
  // tracked are searched under it (a lamp switched off dims every marker alike).
  std::vector<double> gains;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    if (result.robots[i].visible) gains.push_back(states_[i].gain);
  }
  if (gains.empty()) return;
  std::nth_element(gains.begin(), gains.begin() + static_cast<long>(gains.size() / 2), gains.end());
  const double g = gains[gains.size() / 2];
  if (std::abs(g / global_gain_ - 1.0) > 0.005) global_lighting_ = LightingMap(Rgb{g, g, g});
  global_gain_ = g;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    State& s = states_[i];
    if (s.visible || result.robots[i].visible) continue;
    s.gain = g;  // a robot out of sight follows the arena's light
    s.lighting = global_lighting_;
  }
}

void Tracker::reportLost(Timestamp stamp, TrackResult& result) {
  for (std::size_t i = 0; i < states_.size(); ++i) {
    State& s = states_[i];
    const auto& r = config_.robots[i];
    if (result.robots[i].visible) {
      if (s.lost_reported) {
        result.events.push_back(
            {stamp, r.id, EventKind::robot_reacquired, fmt::format("robot {} ({}) seen again", r.id.value, r.name)});
      }
      s.lost_reported = false;
      lost_since_[i] = stamp;
      continue;
    }
    if (s.lost_reported || toSeconds(stamp - lost_since_[i]) < config_.tracking.lost_event_s) continue;
    s.lost_reported = true;
    result.events.push_back(
        {stamp, r.id, EventKind::robot_lost,
         fmt::format("robot {} ({}) not seen for {:.1f} s ({}); check its marker or recalibrate its colour", r.id.value,
                     r.name, toSeconds(stamp - lost_since_[i]), result.robots[i].reason)});
  }
}

TrackResult Tracker::process(const cv::Mat& bgr, Timestamp stamp) {
  MOREPUCKS_THROW_UNLESS(bgr.type() == CV_8UC3, "the tracker needs 8-bit BGR frames");
  MOREPUCKS_THROW_UNLESS(bgr.cols == config_.camera.width_px && bgr.rows == config_.camera.height_px,
                         "frame size differs from the configured camera size");
  TrackResult result;
  result.stamp = stamp;
  result.sequence = counters_.frames++;
  const std::size_t n = config_.robots.size();
  if (counters_.frames == 1 || lost_since_.size() != n) lost_since_.assign(n, stamp);
  marker_rgb_.resize(n);
  result.robots.resize(n);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<bool> pending(n, true);
  for (std::size_t i = 0; i < n; ++i) {
    TrackedRobot& r = result.robots[i];
    r.id = config_.robots[i].id;
    r.pose = Pose2D{nan, nan, nan};
    r.reason = "not found";
  }
  // 1. Local search around the last position (cheap: a small window per robot).
  for (std::size_t i = 0; i < n; ++i) {
    if (trackLocally(bgr, i, stamp, result.robots[i])) pending[i] = false;
  }
  // 2. Full-frame fallback for the robots still missing.
  if (std::any_of(pending.begin(), pending.end(), [](bool p) { return p; })) {
    searchFullFrame(bgr, stamp, pending, result);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (pending[i]) {
      ++states_[i].lost_frames;
    } else {
      adaptLighting(i, stamp, result);
    }
  }
  updateGlobalLighting(result);
  reportLost(stamp, result);
  last_stamp_ = result.stamp;
  last_sequence_ = result.sequence;
  for (std::size_t i = 0; i < n; ++i) {
    TrackedRobot& r = result.robots[i];
    states_[i].visible = r.visible;
    r.lighting_gain = states_[i].gain;
    r.adapted_colour = adaptedColor(i);
    r.lost = states_[i].lost_reported;
    r.drifted = states_[i].drift_reported;
  }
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
