// SPDX-License-Identifier: GPL-3.0-or-later
// Wheel calibration by least squares over a run's camera track and step counts (see
// odometry_calibration.hpp).
#include "morepucks/app/odometry_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "morepucks/app/replay.hpp"
#include "morepucks/model/angles.hpp"

namespace morepucks::app {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct TrackPoint {
  double t_s;
  Pose2D pose;
};

/// One window: what the counters did, what the camera saw.
struct Window {
  double sum_steps;   ///< left + right
  double diff_steps;  ///< right - left
  double forward_m;   ///< the camera's arc length along the robot's heading
  double turn_rad;
};

/// The camera pose at t_s, interpolated between two frames at most 0.1 s apart around it.
std::optional<Pose2D> cameraAt(const std::vector<TrackPoint>& track, double t_s) {
  const auto after =
      std::lower_bound(track.begin(), track.end(), t_s, [](const TrackPoint& p, double t) { return p.t_s < t; });
  if (after == track.end() || after == track.begin()) {
    return after != track.end() && after->t_s == t_s ? std::make_optional(after->pose) : std::nullopt;
  }
  const TrackPoint& b = *after;
  const TrackPoint& a = *(after - 1);
  if (b.t_s - a.t_s > 0.1) {
    return std::nullopt;
  }
  const double f = (t_s - a.t_s) / (b.t_s - a.t_s);
  return Pose2D{a.pose.x_m + f * (b.pose.x_m - a.pose.x_m), a.pose.y_m + f * (b.pose.y_m - a.pose.y_m),
                wrapToPi(a.pose.theta_rad + f * angleDifference(b.pose.theta_rad, a.pose.theta_rad))};
}

std::vector<Window> windowsOf(const std::vector<TrackPoint>& track, const std::vector<OdometrySample>& counters,
                              const CalibrationOptions& o) {
  std::vector<Window> out;
  std::size_t i = 0;
  while (i < counters.size()) {
    const double t0 = toSeconds(counters[i].t);
    std::size_t j = i + 1;
    while (j < counters.size() && toSeconds(counters[j].t) - t0 < o.window_s) {
      ++j;
    }
    if (j >= counters.size()) {
      break;
    }
    const OdometrySample& a = counters[i];
    const OdometrySample& b = counters[j];
    const double dt = toSeconds(b.t) - t0;
    const double dl = static_cast<double>(b.left_steps - a.left_steps);
    const double dr = static_cast<double>(b.right_steps - a.right_steps);
    const double max_steps = 1.2 * o.nominal.max_speed_steps_s * dt + 20.0;
    const auto p0 = cameraAt(track, t0);
    const auto p1 = cameraAt(track, toSeconds(b.t));
    i = j;
    if (!p0 || !p1 || std::abs(dl) > max_steps || std::abs(dr) > max_steps || dt > 3.0 * o.window_s) {
      continue;  // unseen at an end, restarted counters, or a gap in the counters
    }
    const double turn = angleDifference(p1->theta_rad, p0->theta_rad);
    const double mid = p0->theta_rad + 0.5 * turn;
    const double chord = (p1->x_m - p0->x_m) * std::cos(mid) + (p1->y_m - p0->y_m) * std::sin(mid);
    const double half = 0.5 * turn;
    const double arc = std::abs(half) < 1e-6 ? chord : chord * half / std::sin(half);
    out.push_back({dl + dr, dr - dl, arc, turn});
  }
  return out;
}

/// Least squares of y = k x through the origin, with one pass dropping residuals over 4 MADs.
struct Fit {
  double k = 0.0;
  double std = 0.0;
  std::size_t used = 0;
};

Fit fitThroughOrigin(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<bool> keep(x.size(), true);
  Fit f;
  for (int pass = 0; pass < 2; ++pass) {
    double sxy = 0.0;
    double sxx = 0.0;
    for (std::size_t n = 0; n < x.size(); ++n) {
      if (keep[n]) {
        sxy += x[n] * y[n];
        sxx += x[n] * x[n];
      }
    }
    if (!(sxx > 0.0)) {
      return {};
    }
    f.k = sxy / sxx;
    std::vector<double> residuals;
    for (std::size_t n = 0; n < x.size(); ++n) {
      residuals.push_back(std::abs(y[n] - f.k * x[n]));
    }
    std::vector<double> sorted = residuals;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double mad = sorted[sorted.size() / 2];
    double ss = 0.0;
    f.used = 0;
    for (std::size_t n = 0; n < x.size(); ++n) {
      keep[n] = pass == 0 ? residuals[n] <= 4.0 * 1.4826 * mad + 1e-12 : keep[n];
      if (keep[n]) {
        ss += residuals[n] * residuals[n];
        ++f.used;
      }
    }
    f.std = f.used > 1 ? std::sqrt(ss / static_cast<double>(f.used - 1) / sxx) : 0.0;
  }
  return f;
}

WheelCalibration calibrateRobot(const std::vector<TrackPoint>& track, const std::vector<OdometrySample>& counters,
                                const CalibrationOptions& o) {
  WheelCalibration c;
  const std::vector<Window> windows = windowsOf(track, counters, o);
  const double per_step_per_m = kPi / o.nominal.steps_per_revolution;  // metres per step per metre of diameter
  std::vector<double> x;
  std::vector<double> y;
  for (const Window& w : windows) {
    x.push_back(0.5 * w.sum_steps * per_step_per_m);
    y.push_back(w.forward_m);
    c.distance_m += std::abs(w.forward_m);
    c.rotation_rad += std::abs(w.turn_rad);
  }
  c.windows = windows.size();
  const Fit d = fitThroughOrigin(x, y);
  if (c.distance_m < o.min_distance_m || d.used == 0 || !(d.k > 0.0)) {
    return c;
  }
  c.wheel_diameter_m = d.k;
  c.wheel_diameter_std_m = d.std;
  c.windows = d.used;
  // turn = (metres per step) * (right - left) / axle: fit 1 / axle with the diameter found.
  x.clear();
  y.clear();
  for (const Window& w : windows) {
    x.push_back(w.diff_steps * per_step_per_m * d.k);
    y.push_back(w.turn_rad);
  }
  const Fit inv_b = fitThroughOrigin(x, y);
  if (c.rotation_rad >= o.min_rotation_rad && inv_b.k > 0.0) {
    c.axle_length_m = 1.0 / inv_b.k;
    c.axle_length_std_m = inv_b.std / (inv_b.k * inv_b.k);
  }
  return c;
}

}  // namespace

std::map<RobotId, WheelCalibration> calibrateOdometry(const std::vector<WorldSnapshot>& camera,
                                                      const std::map<RobotId, std::vector<OdometrySample>>& odometry,
                                                      const CalibrationOptions& options) {
  std::map<RobotId, std::vector<TrackPoint>> tracks;
  for (const auto& s : camera) {
    for (const auto& r : s.robots) {
      if (r.visible && r.source == PoseSource::camera) {
        tracks[r.id].push_back({toSeconds(s.stamp), r.pose});
      }
    }
  }
  std::map<RobotId, WheelCalibration> out;
  for (const auto& [id, samples] : odometry) {
    std::vector<OdometrySample> sorted = samples;
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const OdometrySample& a, const OdometrySample& b) { return a.t < b.t; });
    auto& track = tracks[id];
    std::sort(track.begin(), track.end(), [](const TrackPoint& a, const TrackPoint& b) { return a.t_s < b.t_s; });
    out[id] = calibrateRobot(track, sorted, options);
  }
  return out;
}

std::map<RobotId, WheelCalibration> calibrateRun(const std::string& run_dir, const CalibrationOptions& options) {
  const auto dir = std::filesystem::path(run_dir);
  const std::vector<WorldSnapshot> camera = readPosesCsv((dir / "poses.csv").string());
  std::map<RobotId, std::vector<OdometrySample>> by_robot;
  for (const auto& [frame, samples] : readOdometryCsv((dir / "odometry.csv").string())) {
    for (const auto& s : samples) {
      by_robot[s.robot].push_back(s);
    }
  }
  return calibrateOdometry(camera, by_robot, options);
}

nlohmann::json calibrationToJson(const std::map<RobotId, WheelCalibration>& result, const CalibrationOptions& o) {
  nlohmann::json robots = nlohmann::json::object();
  for (const auto& [id, c] : result) {
    nlohmann::json j = {{"windows", c.windows}, {"distance_m", c.distance_m}, {"rotation_rad", c.rotation_rad}};
    j["wheel_diameter_m"] = c.wheel_diameter_m ? nlohmann::json(*c.wheel_diameter_m) : nlohmann::json(nullptr);
    j["wheel_diameter_std_m"] = c.wheel_diameter_std_m;
    j["axle_length_m"] = c.axle_length_m ? nlohmann::json(*c.axle_length_m) : nlohmann::json(nullptr);
    j["axle_length_std_m"] = c.axle_length_std_m;
    robots[std::to_string(id.value)] = std::move(j);
  }
  return {{"nominal",
           {{"wheel_diameter_m", o.nominal.wheel_diameter_m},
            {"axle_length_m", o.nominal.axle_m},
            {"steps_per_revolution", o.nominal.steps_per_revolution}}},
          {"window_s", o.window_s},
          {"robots", std::move(robots)}};
}

}  // namespace morepucks::app
