// SPDX-License-Identifier: GPL-3.0-or-later
// An independent oracle for the experiment serialiser: two typed experiments compared field by
// field (GoogleTest expectations), without writing either of them.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/app/experiment.hpp"

namespace morepucks::app::test {

inline void expectSameVec(Vec2 a, Vec2 b, const std::string& what) {
  EXPECT_EQ(a.x, b.x) << what;
  EXPECT_EQ(a.y, b.y) << what;
}

inline void expectSamePoints(const std::vector<Vec2>& a, const std::vector<Vec2>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) expectSameVec(a[i], b[i], what);
}

inline void expectSameArena(const Arena& a, const Arena& b) {
  EXPECT_EQ(a.width_m, b.width_m);
  EXPECT_EQ(a.height_m, b.height_m);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    ASSERT_EQ(a.obstacles[i].index(), b.obstacles[i].index()) << "obstacle " << i;
    if (const auto* c = std::get_if<CircleObstacle>(&a.obstacles[i])) {
      expectSameVec(c->center_m, std::get<CircleObstacle>(b.obstacles[i]).center_m, "obstacle centre");
      EXPECT_EQ(c->radius_m, std::get<CircleObstacle>(b.obstacles[i]).radius_m);
    } else {
      expectSamePoints(std::get<PolygonObstacle>(a.obstacles[i]).polygon.vertices,
                       std::get<PolygonObstacle>(b.obstacles[i]).polygon.vertices, "obstacle polygon");
    }
  }
}

inline void expectSameVision(const vision::VisionConfig& a, const vision::VisionConfig& b) {
  expectSameArena(a.arena, b.arena);
  for (std::size_t i = 0; i < 4; ++i) expectSameVec(a.image_corners_px[i], b.image_corners_px[i], "corner");
  EXPECT_EQ(a.camera.width_px, b.camera.width_px);
  EXPECT_EQ(a.camera.height_px, b.camera.height_px);
  EXPECT_EQ(a.camera.fps, b.camera.fps);
  EXPECT_EQ(a.camera.height_m, b.camera.height_m);
  expectSameVec(a.camera.nadir_m, b.camera.nadir_m, "nadir");
  EXPECT_EQ(a.camera.camera_matrix, b.camera.camera_matrix);
  EXPECT_EQ(a.camera.distortion, b.camera.distortion);
  EXPECT_EQ(a.marker.side_m, b.marker.side_m);
  EXPECT_EQ(a.marker.triangle_base_m, b.marker.triangle_base_m);
  EXPECT_EQ(a.marker.triangle_height_m, b.marker.triangle_height_m);
  EXPECT_EQ(a.marker.height_m, b.marker.height_m);
  const auto& t = a.tracking;
  const auto& u = b.tracking;
  EXPECT_EQ(t.color_tolerance, u.color_tolerance);
  EXPECT_EQ(t.gain_min, u.gain_min);
  EXPECT_EQ(t.gain_max, u.gain_max);
  EXPECT_EQ(t.max_speed_m_s, u.max_speed_m_s);
  EXPECT_EQ(t.jump_margin_m, u.jump_margin_m);
  EXPECT_EQ(t.localizer, u.localizer);
  EXPECT_EQ(t.lost_event_s, u.lost_event_s);
  EXPECT_EQ(t.adapt_rate, u.adapt_rate);
  EXPECT_EQ(t.drift_limit, u.drift_limit);
  ASSERT_EQ(a.robots.size(), b.robots.size());
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    EXPECT_EQ(a.robots[i].id, b.robots[i].id);
    EXPECT_EQ(a.robots[i].name, b.robots[i].name);
    EXPECT_EQ(a.robots[i].triangle, b.robots[i].triangle);
    EXPECT_EQ(a.robots[i].color.mean, b.robots[i].color.mean);
    EXPECT_EQ(a.robots[i].color.std, b.robots[i].color.std);
  }
}

inline void expectSameShape(const Shape& a, const Shape& b, const std::string& name) {
  ASSERT_EQ(a.index(), b.index()) << name;
  if (const auto* c = std::get_if<ClosedCurve>(&a)) {
    const CurveDefinition d = c->definition();
    const CurveDefinition e = std::get<ClosedCurve>(b).definition();
    EXPECT_EQ(d.kind, e.kind) << name;
    expectSameVec(d.center_m, e.center_m, name);
    EXPECT_EQ(d.semi_axis_x_m, e.semi_axis_x_m) << name;
    EXPECT_EQ(d.semi_axis_y_m, e.semi_axis_y_m) << name;
    EXPECT_EQ(d.rotation_rad, e.rotation_rad) << name;
    expectSamePoints(d.points_m, e.points_m, name);
    EXPECT_EQ(d.fit, e.fit) << name;
    EXPECT_EQ(c->length_m(), std::get<ClosedCurve>(b).length_m()) << name;
  } else if (const auto* p = std::get_if<Polygon>(&a)) {
    expectSamePoints(p->vertices, std::get<Polygon>(b).vertices, name);
  } else {
    expectSamePoints(std::get<PointSet>(a), std::get<PointSet>(b), name);
  }
}

inline void expectSameRobot(const ExperimentRobot& a, const ExperimentRobot& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.port, b.port);
  EXPECT_EQ(a.firmware, b.firmware);
  EXPECT_EQ(a.radio, b.radio);
  EXPECT_EQ(a.adapter, b.adapter);
  EXPECT_EQ(a.controller, b.controller);
  EXPECT_EQ(a.params.toJson(), b.params.toJson()) << "robot " << a.id.value;
  ASSERT_EQ(a.initial_pose.has_value(), b.initial_pose.has_value());
  if (a.initial_pose) {
    EXPECT_EQ(*a.initial_pose, *b.initial_pose);
  }
  EXPECT_EQ(a.model.lookahead_m, b.model.lookahead_m);
  EXPECT_EQ(a.model.epuck.wheel_diameter_m, b.model.epuck.wheel_diameter_m);
  EXPECT_EQ(a.model.epuck.axle_m, b.model.epuck.axle_m);
  EXPECT_EQ(a.widgets, b.widgets);
}

inline void expectSameExperiment(const Experiment& a, const Experiment& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.plugins, b.plugins);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.camera.device, b.camera.device);
  EXPECT_EQ(a.camera.width_px, b.camera.width_px);
  EXPECT_EQ(a.camera.height_px, b.camera.height_px);
  EXPECT_EQ(a.camera.fps, b.camera.fps);
  EXPECT_EQ(a.camera.fourcc, b.camera.fourcc);
  EXPECT_EQ(a.camera.auto_exposure, b.camera.auto_exposure);
  EXPECT_EQ(a.camera.exposure, b.camera.exposure);
  EXPECT_EQ(a.camera.gain, b.camera.gain);
  EXPECT_EQ(a.camera.auto_white_balance, b.camera.auto_white_balance);
  EXPECT_EQ(a.camera.white_balance_k, b.camera.white_balance_k);
  EXPECT_EQ(a.video_path, b.video_path);
  EXPECT_EQ(a.video_pacing, b.video_pacing);
  expectSameVision(a.vision, b.vision);
  EXPECT_EQ(a.control_rate_hz, b.control_rate_hz);
  EXPECT_EQ(a.channel.sensing_range_m, b.channel.sensing_range_m);
  EXPECT_EQ(a.channel.communication_range_m, b.channel.communication_range_m);
  EXPECT_EQ(a.channel.delay_s, b.channel.delay_s);
  EXPECT_EQ(a.channel.loss_probability, b.channel.loss_probability);
  EXPECT_EQ(a.channel.symmetric_loss, b.channel.symmetric_loss);
  EXPECT_EQ(a.channel.weight_threshold, b.channel.weight_threshold);
  ASSERT_EQ(a.geometry.names(), b.geometry.names());
  for (const auto& [name, shape] : a.geometry) expectSameShape(shape, *b.geometry.find(name), name);
  EXPECT_EQ(a.safety.max_pose_age_s, b.safety.max_pose_age_s);
  EXPECT_EQ(a.safety.arena_margin_m, b.safety.arena_margin_m);
  EXPECT_EQ(a.safety.stop_on_degraded_link, b.safety.stop_on_degraded_link);
  EXPECT_EQ(a.safety.max_position_std_m, b.safety.max_position_std_m);
  EXPECT_EQ(a.pose_source, b.pose_source);
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.record.video, b.record.video);
  EXPECT_EQ(a.record.video_overlay, b.record.video_overlay);
  EXPECT_EQ(a.simulation.seed, b.simulation.seed);
  EXPECT_EQ(a.simulation.latency_ms, b.simulation.latency_ms);
  EXPECT_EQ(a.simulation.jitter_ms, b.simulation.jitter_ms);
  EXPECT_EQ(a.simulation.noise_sigma, b.simulation.noise_sigma);
  EXPECT_EQ(a.simulation.wheel_diameter_error, b.simulation.wheel_diameter_error);
  EXPECT_EQ(a.simulation.wheel_error, b.simulation.wheel_error);
  EXPECT_EQ(a.simulation.collisions, b.simulation.collisions);
  ASSERT_EQ(a.simulation.occlusions.size(), b.simulation.occlusions.size());
  for (std::size_t i = 0; i < a.simulation.occlusions.size(); ++i) {
    EXPECT_EQ(a.simulation.occlusions[i].t_s, b.simulation.occlusions[i].t_s);
    EXPECT_EQ(a.simulation.occlusions[i].duration_s, b.simulation.occlusions[i].duration_s);
    expectSameVec(a.simulation.occlusions[i].center_m, b.simulation.occlusions[i].center_m, "occlusion centre");
    expectSameVec(a.simulation.occlusions[i].radii_m, b.simulation.occlusions[i].radii_m, "occlusion radii");
  }
  EXPECT_EQ(a.simulation.reply_loss_probability, b.simulation.reply_loss_probability);
  ASSERT_EQ(a.simulation.camera_stalls.size(), b.simulation.camera_stalls.size());
  for (std::size_t i = 0; i < a.simulation.camera_stalls.size(); ++i) {
    EXPECT_EQ(a.simulation.camera_stalls[i].t_s, b.simulation.camera_stalls[i].t_s);
    EXPECT_EQ(a.simulation.camera_stalls[i].duration_s, b.simulation.camera_stalls[i].duration_s);
  }
  EXPECT_EQ(control::toJson(a.safety_filter), control::toJson(b.safety_filter));
  ASSERT_EQ(a.success.has_value(), b.success.has_value());
  if (a.success) {
    EXPECT_EQ(a.success->metric, b.success->metric);
    EXPECT_EQ(a.success->op, b.success->op);
    EXPECT_EQ(a.success->value, b.success->value);
  }
  ASSERT_EQ(a.robots.size(), b.robots.size());
  for (std::size_t i = 0; i < a.robots.size(); ++i) expectSameRobot(a.robots[i], b.robots[i]);
}

}  // namespace morepucks::app::test
