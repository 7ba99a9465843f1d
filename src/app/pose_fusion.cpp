// SPDX-License-Identifier: GPL-3.0-or-later
// The poses the controllers get, camera alone or fused with the step counters (see pose_fusion.hpp).
#include "morepucks/app/pose_fusion.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "small_turns.hpp"

namespace morepucks::app {

namespace {

const Timestamp kCameraKept = fromSeconds(1.0);  ///< how long camera poses are kept for the slip watch

}  // namespace

EstimatorConfig estimatorConfigFor(const ExperimentRobot& robot) {
  EstimatorConfig c;
  c.geometry = robot.model.epuck;
  return c;
}

PoseFusion::PoseFusion(const Experiment& experiment) : fused_(experiment.pose_source == PoseSourceMode::fused) {
  for (const auto& r : experiment.robots) {
    configs_[r.id] = estimatorConfigFor(r);
  }
}

void PoseFusion::setRobot(const ExperimentRobot& robot) {
  configs_[robot.id] = estimatorConfigFor(robot);
  robots_.erase(robot.id);
}

void PoseFusion::removeRobot(RobotId id) {
  configs_.erase(id);
  robots_.erase(id);
}

PoseFusion::Robot& PoseFusion::robot(RobotId id) {
  auto it = robots_.find(id);
  if (it == robots_.end()) {
    const auto c = configs_.find(id);
    Robot fresh;
    fresh.estimator = OdometryEstimator(c == configs_.end() ? EstimatorConfig{} : c->second);
    it = robots_.emplace(id, std::move(fresh)).first;
  }
  return it->second;
}

WorldSnapshot PoseFusion::update(const WorldSnapshot& camera, const std::vector<OdometrySample>& samples) {
  if (!fused_) {
    return camera;
  }
  for (const auto& s : samples) {
    robot(s.robot).estimator.addCounters(s.t, s.left_steps, s.right_steps);
  }
  WorldSnapshot out = camera;
  for (RobotObservation& o : out.robots) {
    Robot& r = robot(o.id);
    if (o.visible) {
      r.estimator.addCamera(camera.stamp, o.pose);
      r.camera.push_back({camera.stamp, o.pose, std::nullopt, std::nullopt});
      while (r.camera.size() > 1 && r.camera.front().t < camera.stamp - kCameraKept) {
        r.camera.pop_front();
      }
    }
    const Pose2D seen = o.pose;
    const std::optional<PoseEstimate> e = fuse(r, o, camera.stamp);
    if (o.visible && e) {
      double c = e->cos_theta;
      double sn = e->sin_theta;
      small_turns::turn(c, sn, small_turns::wrapped(seen.theta_rad - e->pose.theta_rad));
      r.camera.back().cos_sin = std::make_pair(c, sn);
    }
    watchSlip(o.id, r);
  }
  return out;
}

std::optional<PoseEstimate> PoseFusion::fuse(Robot& r, RobotObservation& o, Timestamp stamp) {
  if (!r.estimator.hasCounters()) {
    return std::nullopt;  // no counters from this robot's link (yet): the camera's pose
  }
  std::optional<PoseEstimate> e = r.estimator.estimateAt(stamp);
  if (!e) {
    return e;  // never seen by the camera: nothing to start from
  }
  r.left_scale = e->left_scale;
  r.right_scale = e->right_scale;
  o.pose = e->pose;
  o.velocity = e->twist;
  o.pos_std_m = e->pos_std_m;
  if (o.visible) {
    o.source = PoseSource::fused;
    o.age_s = 0.0;
  } else {
    o.source = PoseSource::predicted;
    // How old the newest measurement behind the prediction is: the counters, unless they stopped.
    const Timestamp newest = e->last_counters ? std::max(*e->last_counters, e->last_camera) : e->last_camera;
    o.age_s = std::max(0.0, toSeconds(stamp - newest));
  }
  return e;
}

void PoseFusion::watchSlip(RobotId id, Robot& r) {
  // The newest camera pose the counters have passed, not yet checked, against one a window before.
  const Timestamp window = fromSeconds(slip_.window_s);
  const std::optional<Timestamp> newest = r.estimator.newestCounters();
  for (auto c1 = r.camera.rbegin(); c1 != r.camera.rend(); ++c1) {
    if (c1->t <= r.checked || !newest) {
      return;
    }
    if (c1->t > *newest) {
      continue;  // the counters have not passed it yet
    }
    const auto n1 = r.estimator.countersAt(c1->t);
    if (!n1) {
      continue;
    }
    c1->counters = n1;  // (kept: a window later this pose is the check's start)
    // The newest camera pose at least a window older (the poses are in time order; a window is a
    // dozen frames back, walked in memory order rather than searched).
    const Timestamp before = c1->t - window;
    auto c0 = std::next(c1);
    while (c0 != r.camera.rend() && c0->t > before) {
      ++c0;
    }
    if (c0 == r.camera.rend() || c0->t < c1->t - 2 * window) {
      return;
    }
    const auto n0 = c0->counters ? c0->counters : r.estimator.countersAt(c0->t);
    if (!n0) {
      return;
    }
    r.checked = c1->t;
    // Where the wheels say the robot went from c0 (one arc with the estimated wheel sizes).
    const EpuckGeometry& g = r.estimator.config().geometry;
    const double m = g.metresPerStep();
    const double dl = r.left_scale * m * (n1->first - n0->first);
    const double dr = r.right_scale * m * (n1->second - n0->second);
    const double ds = 0.5 * (dl + dr);
    // The arc's mean heading: c0's turned by half the wheels' turn.
    const double half_turn = 0.5 * (dr - dl) / g.axle_m;
    double c_phi = 0.0;
    double s_phi = 0.0;
    if (c0->cos_sin) {
      c_phi = c0->cos_sin->first;
      s_phi = c0->cos_sin->second;
      small_turns::turn(c_phi, s_phi, half_turn);
    } else {
      c_phi = std::cos(c0->pose.theta_rad + half_turn);
      s_phi = std::sin(c0->pose.theta_rad + half_turn);
    }
    const Vec2 wheels{c0->pose.x_m + ds * c_phi, c0->pose.y_m + ds * s_phi};
    const double ex = wheels.x - c1->pose.x_m;
    const double ey = wheels.y - c1->pose.y_m;
    const double discrepancy = std::sqrt(ex * ex + ey * ey);
    const bool slipping = r.estimator.slipping();
    r.over = discrepancy > slip_.threshold_m ? r.over + 1 : 0;
    r.under = discrepancy < 0.5 * slip_.threshold_m ? r.under + 1 : 0;
    if (!slipping && r.over >= slip_.checks_to_begin) {
      r.estimator.setSlipping(true);
      ++r.slips;
      events_.push_back({c1->t, id, EventKind::wheel_slip,
                         fmt::format("robot {}: its wheels and the camera disagree by {:.1f} cm over {:.1f} s "
                                     "(pushing a wall or a robot?); its odometry is trusted less",
                                     id.value, discrepancy * 100.0, slip_.window_s),
                         fmt::format("{:.4f}", discrepancy)});
    } else if (slipping && r.under >= slip_.checks_to_clear) {
      r.estimator.setSlipping(false);
      events_.push_back(
          {c1->t, id, EventKind::wheel_slip_cleared, fmt::format("robot {}: wheels and camera agree again", id.value)});
    }
    return;
  }
}

std::vector<Event> PoseFusion::takeEvents() {
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

std::map<RobotId, PoseFusion::RobotReport> PoseFusion::report() const {
  std::map<RobotId, RobotReport> out;
  for (const auto& [id, r] : robots_) {
    if (r.estimator.hasCounters()) {
      out[id] = {r.left_scale, r.right_scale, r.slips, r.estimator.slipping()};
    }
  }
  return out;
}

}  // namespace morepucks::app
