// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <QImage>
#include <QPainter>
#include <QPen>
#include <QWidget>
#include <deque>
#include <map>
#include <set>
#include <vector>

#include "morepucks/model/arena.hpp"
#include "morepucks/model/geometry_set.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/vision/calibration.hpp"

namespace morepucks::gui {

/// The live arena: the camera image (or the simulated render) with overlays: obstacles, the
/// experiment's shared geometry (curves, polygons, point sets), ROIs,
/// poses and ids, trails, the sensing and communication graphs, desired positions, stopped robots
/// in red. Shows the mouse position in arena metres.
/// Zoom with the wheel. GUI thread only.
class ArenaView : public QWidget {
  Q_OBJECT

 public:
  /// The sensing graph is drawn within `sensing_range_m`; the communication graph too (dotted)
  /// when `communication_range_m` differs.
  ArenaView(const vision::VisionConfig& config, double sensing_range_m, double communication_range_m,
            QWidget* parent = nullptr);
  void setFrame(const QImage& image);
  void setSnapshot(const WorldSnapshot& snapshot);
  /// Robots the safety gate holds, with the reason (drawn in red beside them); id 0: every robot.
  void setStopped(const std::map<int, std::string>& reasons) { stopped_ = reasons; }
  const std::map<int, std::string>& stopped() const { return stopped_; }
  /// Desired positions the controllers report (diagnostics target_x_m / target_y_m): the robot's
  /// place in the formation, its goal, its point on the curve. Drawn as crosses linked to the robot.
  void setTargets(const std::map<int, Vec2>& targets_m) { targets_ = targets_m; }
  const std::map<int, Vec2>& targets() const { return targets_; }
  /// Which curve each robot tracks (a curve-tracking controller's `curve_index` diagnostic; -1: on
  /// none): drawn as a ring in the curve's colour and a label.
  void setCurveMembership(const std::map<int, int>& curve_by_robot) { curves_ = curve_by_robot; }
  const std::map<int, int>& curveMembership() const { return curves_; }
  /// The robots whose command the safety filter changed at the last control step (its
  /// safety_filter_active diagnostic): drawn with a yellow ring and a "filtered" label.
  void setFiltered(const std::set<int>& ids) { filtered_ = ids; }
  const std::set<int>& filtered() const { return filtered_; }
  /// Robots the tracker has lost (unseen for longer than tracking.lost_event_s): named in a banner,
  /// and drawn as a dashed ring where they were last seen.
  void setLost(const std::set<int>& ids) { lost_ = ids; }
  /// Robots whose wheels slip (wheel_slip events), with the discrepancy shown.
  void setSlipping(const std::map<int, std::string>& slips) { slipping_ = slips; }
  const std::map<int, std::string>& slipping() const { return slipping_; }
  const std::set<int>& lost() const { return lost_; }
  /// The poses drawn now (the runtime's: fused or predicted where the estimator made them).
  const WorldSnapshot& snapshot() const { return snapshot_; }
  /// The colour of curve `index` in the view (a fixed palette, repeating after eight).
  static QColor curveColour(int index);
  /// The named geometry the controllers refer to (the experiment's "geometry"): drawn in green.
  void setGeometry(const GeometrySet& geometry) { geometry_ = geometry; }
  /// The regions the localizer analysed in the latest frame, in image pixels, by robot id.
  void setRois(const std::map<int, QRectF>& rois_px) { rois_ = rois_px; }
  const std::map<int, QRectF>& rois() const { return rois_; }
  /// New calibration (arena corners clicked, colours sampled): overlays follow it; trails restart.
  void setVisionConfig(const vision::VisionConfig& config);
  std::uint64_t framesShown() const { return frames_; }
  /// Widget position of an image pixel (for tests and overlays).
  QPointF imageToWidget(Vec2 px) const;
  /// Image pixel under a widget position.
  Vec2 widgetToImage(QPointF p) const;

 signals:
  void mouseArena(double x_m, double y_m);
  /// A left click, in image pixels.
  void clickedImage(double x_px, double y_px);

 protected:
  void paintEvent(QPaintEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;

 private:
  QPointF toWidget(Vec2 arena_m) const;
  /// Edges between visible robots at most range_m apart.
  void drawDiskGraph(QPainter& painter, double range_m, const QPen& pen) const;
  /// Each visible robot (ring, heading, id, curve, gate reason) and each lost one where last seen.
  void drawRobots(QPainter& painter) const;
  /// The "ALL STOPPED" and "LOST" lines at the top of the image rectangle `r`.
  void drawBanners(QPainter& painter, const QRectF& r) const;
  QRectF imageRect() const;
  void drawGeometry(QPainter& painter) const;

  vision::Calibration calibration_;
  std::vector<Obstacle> obstacles_;  // of the arena, from the vision config
  GeometrySet geometry_;
  QSize image_size_;
  double range_m_;
  double comm_range_m_;
  QImage image_;
  WorldSnapshot snapshot_;
  std::map<int, std::deque<QPointF>> trails_;  // image pixels
  std::map<int, std::string> stopped_;
  std::map<int, Vec2> targets_;
  std::map<int, int> curves_;
  std::set<int> filtered_;
  std::set<int> lost_;
  std::map<int, std::string> slipping_;
  std::map<int, QRectF> rois_;
  double zoom_ = 1.0;
  std::uint64_t frames_ = 0;
};

}  // namespace morepucks::gui
