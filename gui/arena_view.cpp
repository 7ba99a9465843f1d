// SPDX-License-Identifier: GPL-3.0-or-later
#include "arena_view.hpp"

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>
#include <cmath>

namespace morepucks::gui {

ArenaView::ArenaView(const vision::VisionConfig& config, double sensing_range_m, double communication_range_m,
                     QWidget* parent)
    : QWidget(parent),
      calibration_(config),
      obstacles_(config.arena.obstacles),
      image_size_(config.camera.width_px, config.camera.height_px),
      range_m_(sensing_range_m),
      comm_range_m_(communication_range_m) {
  setMouseTracking(true);
  setMinimumSize(320, 240);
}

void ArenaView::setVisionConfig(const vision::VisionConfig& config) {
  calibration_ = vision::Calibration(config);
  obstacles_ = config.arena.obstacles;
  image_size_ = QSize(config.camera.width_px, config.camera.height_px);
  trails_.clear();
  update();
}

void ArenaView::setFrame(const QImage& image) {
  image_ = image;
  ++frames_;
  update();
}

void ArenaView::setSnapshot(const WorldSnapshot& snapshot) {
  snapshot_ = snapshot;
  for (const auto& r : snapshot.robots) {
    if (r.visible) {
      const Vec2 px = calibration_.toImage(r.pose.position(), 0.0);
      auto& t = trails_[r.id.value];
      t.emplace_back(px.x, px.y);
      while (t.size() > 300) {
        t.pop_front();
      }
    }
  }
  update();
}

QRectF ArenaView::imageRect() const {
  const double s = zoom_ * std::min(width() / static_cast<double>(image_size_.width()),
                                    height() / static_cast<double>(image_size_.height()));
  const double w = image_size_.width() * s;
  const double h = image_size_.height() * s;
  return {(width() - w) / 2.0, (height() - h) / 2.0, w, h};
}

QPointF ArenaView::toWidget(Vec2 arena_m) const {
  const Vec2 px = calibration_.toImage(arena_m, 0.0);
  const QRectF r = imageRect();
  return {r.left() + px.x * r.width() / image_size_.width(), r.top() + px.y * r.height() / image_size_.height()};
}

void ArenaView::drawDiskGraph(QPainter& p, double range_m, const QPen& pen) const {
  p.setPen(pen);
  for (const auto& [i, j] : diskGraphEdges(snapshot_, range_m)) {
    p.drawLine(toWidget(snapshot_.robots[i].pose.position()), toWidget(snapshot_.robots[j].pose.position()));
  }
}

QColor ArenaView::curveColour(int index) {
  static const QColor palette[] = {QColor(0, 200, 255),   QColor(255, 120, 200), QColor(255, 200, 0),
                                   QColor(160, 120, 255), QColor(0, 230, 160),   QColor(255, 120, 60),
                                   QColor(120, 200, 60),  QColor(255, 255, 255)};
  return palette[static_cast<std::size_t>(std::abs(index)) % 8];
}

void ArenaView::drawGeometry(QPainter& p) const {
  p.setPen(QPen(QColor(60, 220, 90, 220), 1.5));
  p.setBrush(Qt::NoBrush);
  for (const auto& [name, shape] : geometry_) {
    QPolygonF poly;
    if (const auto* c = std::get_if<ClosedCurve>(&shape)) {
      for (const Vec2& q : c->sample(200)) {
        poly << toWidget(q);
      }
    } else if (const auto* g = std::get_if<Polygon>(&shape)) {
      for (const Vec2& v : g->vertices) {
        poly << toWidget(v);
      }
    } else {
      for (const Vec2& q : std::get<PointSet>(shape)) {
        p.drawEllipse(toWidget(q), 4.0, 4.0);
      }
      continue;
    }
    p.drawPolygon(poly);
  }
}

void ArenaView::paintEvent(QPaintEvent* /*event*/) {
  QPainter p(this);
  p.fillRect(rect(), QColor(40, 40, 40));
  const QRectF r = imageRect();
  if (!image_.isNull()) {
    p.drawImage(r, image_);
  }
  p.setRenderHint(QPainter::Antialiasing);
  const double sx = r.width() / image_size_.width();
  // trails
  for (const auto& [id, trail] : trails_) {
    QPainterPath path;
    bool first = true;
    for (const QPointF& q : trail) {
      const QPointF w(r.left() + q.x() * sx, r.top() + q.y() * sx);
      first ? path.moveTo(w) : path.lineTo(w);
      first = false;
    }
    p.setPen(QPen(QColor(255, 220, 0, 140), 1.5));
    p.drawPath(path);
  }
  // obstacles of the arena (what the controllers see in ControlInput::arena)
  p.setPen(QPen(QColor(200, 40, 40, 200), 1.5));
  p.setBrush(QColor(220, 40, 40, 90));
  for (const auto& o : obstacles_) {
    QPolygonF poly;
    if (const auto* c = std::get_if<CircleObstacle>(&o)) {
      for (int k = 0; k < 48; ++k) {
        const double a = 2.0 * M_PI * k / 48.0;
        poly << toWidget(c->center_m + Vec2{std::cos(a), std::sin(a)} * c->radius_m);
      }
    } else {
      for (const Vec2& v : std::get<PolygonObstacle>(o).polygon.vertices) {
        poly << toWidget(v);
      }
    }
    p.drawPolygon(poly);
  }
  p.setBrush(Qt::NoBrush);
  drawGeometry(p);
  // localisation ROIs
  p.setPen(QPen(QColor(255, 255, 255, 150), 1.0));
  for (const auto& [id, roi] : rois_) {
    p.drawRect(QRectF(r.left() + roi.left() * sx, r.top() + roi.top() * sx, roi.width() * sx, roi.height() * sx));
  }
  drawDiskGraph(p, range_m_, QPen(QColor(0, 200, 255, 120), 1.0, Qt::DashLine));  // sensing graph
  // desired positions (formation slots, goals): an orange cross, a thin line from the robot
  for (const auto& [id, target] : targets_) {
    if (!std::isfinite(target.x) || !std::isfinite(target.y)) {
      continue;
    }
    const QPointF t = toWidget(target);
    p.setPen(QPen(QColor(255, 140, 0, 220), 2.0));
    p.drawLine(t + QPointF(-6, -6), t + QPointF(6, 6));
    p.drawLine(t + QPointF(-6, 6), t + QPointF(6, -6));
    const RobotObservation* o = snapshot_.find(RobotId{id});
    if (o != nullptr && o->visible) {
      p.setPen(QPen(QColor(255, 140, 0, 120), 1.0, Qt::DotLine));
      p.drawLine(toWidget(o->pose.position()), t);
    }
  }
  if (comm_range_m_ != range_m_) {  // the communication graph, when it is not the sensing graph
    drawDiskGraph(p, comm_range_m_, QPen(QColor(220, 80, 255, 140), 1.0, Qt::DotLine));
  }
  drawRobots(p);
  drawBanners(p, r);
}

void ArenaView::drawRobots(QPainter& p) const {
  for (const auto& o : snapshot_.robots) {
    if (o.source == PoseSource::predicted) {  // unseen: where the wheels' counters say it is
      const QPointF c = toWidget(o.pose.position());
      const QPointF tip =
          toWidget(o.pose.position() + Vec2{std::cos(o.pose.theta_rad), std::sin(o.pose.theta_rad)} * 0.05);
      const double ring = std::abs(toWidget(o.pose.position() + Vec2{2.0 * o.pos_std_m, 0.0}).x() - c.x());
      p.setPen(QPen(QColor(80, 200, 255), 2.0, Qt::DashLine));
      p.drawEllipse(c, 10.0 * zoom_, 10.0 * zoom_);
      p.drawLine(c, tip);
      p.setPen(QPen(QColor(80, 200, 255, 160), 1.0, Qt::DotLine));
      p.drawEllipse(c, std::max(ring, 2.0), std::max(ring, 2.0));  // two standard deviations
      p.drawText(c + QPointF(12, -12),
                 QString("%1 predicted (%2 mm)").arg(o.id.value).arg(o.pos_std_m * 1000.0, 0, 'f', 1));
    }
    if (const auto slip = slipping_.find(o.id.value); slip != slipping_.end() && o.hasPose()) {
      p.setPen(QPen(QColor(255, 0, 200), 2.0));
      p.drawText(toWidget(o.pose.position()) + QPointF(12, 44),
                 QString("wheels slip (%1)").arg(QString::fromStdString(slip->second)));
    }
    if (o.source == PoseSource::predicted) {
      continue;
    }
    if (!o.visible) {
      if (lost_.count(o.id.value) != 0 && std::isfinite(o.pose.x_m) && std::isfinite(o.pose.y_m)) {
        const QPointF c = toWidget(o.pose.position());  // where it was last seen
        p.setPen(QPen(QColor(255, 160, 0), 2.0, Qt::DashLine));
        p.drawEllipse(c, 12.0 * zoom_, 12.0 * zoom_);
        p.drawText(c + QPointF(14, -12), QString("%1 lost").arg(o.id.value));
      }
      continue;
    }
    const QPointF c = toWidget(o.pose.position());
    const QPointF tip =
        toWidget(o.pose.position() + Vec2{std::cos(o.pose.theta_rad), std::sin(o.pose.theta_rad)} * 0.05);
    const auto reason = stopped_.find(o.id.value);
    const bool stopped = reason != stopped_.end() || stopped_.count(0) != 0;
    p.setPen(QPen(stopped ? QColor(255, 40, 40) : QColor(0, 255, 120), 2.0));
    p.drawEllipse(c, 10.0 * zoom_, 10.0 * zoom_);
    p.drawLine(c, tip);
    p.drawText(c + QPointF(12, -12), QString::number(o.id.value));
    if (const auto curve = curves_.find(o.id.value); curve != curves_.end()) {
      const QColor colour = curve->second >= 0 ? curveColour(curve->second) : QColor(160, 160, 160);
      p.setPen(QPen(colour, 2.0));
      p.drawEllipse(c, 14.0 * zoom_, 14.0 * zoom_);
      p.drawText(c + QPointF(12, 18), curve->second >= 0 ? QString("curve %1").arg(curve->second) : "off curve");
      p.setPen(QPen(stopped ? QColor(255, 40, 40) : QColor(0, 255, 120), 2.0));
    }
    if (filtered_.count(o.id.value) != 0) {  // the safety filter changed its command
      p.setPen(QPen(QColor(255, 230, 0), 2.5));
      p.drawEllipse(c, 17.0 * zoom_, 17.0 * zoom_);
      p.drawText(c + QPointF(-14, 30), "filtered");
      p.setPen(QPen(stopped ? QColor(255, 40, 40) : QColor(0, 255, 120), 2.0));
    }
    if (reason != stopped_.end()) {
      p.drawText(c + QPointF(12, 4), QString::fromStdString(reason->second));  // why the gate holds it
    }
  }
}

void ArenaView::drawBanners(QPainter& p, const QRectF& r) const {
  if (const auto all = stopped_.find(0); all != stopped_.end()) {
    p.setPen(QColor(255, 60, 60));
    p.drawText(QPointF(r.left() + 8, r.top() + 18), "ALL STOPPED: " + QString::fromStdString(all->second));
  }
  if (!lost_.empty()) {
    QStringList ids;
    for (int id : lost_) {
      ids << QString::number(id);
    }
    p.setPen(QColor(255, 160, 0));
    p.drawText(QPointF(r.left() + 8, r.top() + 36),
               "LOST: robot " + ids.join(", ") + " (check the marker or recalibrate its colour)");
  }
}

QPointF ArenaView::imageToWidget(Vec2 px) const {
  const QRectF r = imageRect();
  return {r.left() + px.x * r.width() / image_size_.width(), r.top() + px.y * r.height() / image_size_.height()};
}

Vec2 ArenaView::widgetToImage(QPointF p) const {
  const QRectF r = imageRect();
  return {(p.x() - r.left()) * image_size_.width() / r.width(), (p.y() - r.top()) * image_size_.height() / r.height()};
}

void ArenaView::mouseMoveEvent(QMouseEvent* event) {
  const Vec2 a = calibration_.toArena(widgetToImage(event->pos()));
  emit mouseArena(a.x, a.y);
}

void ArenaView::mousePressEvent(QMouseEvent* event) {
  if (event->button() == Qt::LeftButton) {
    const Vec2 px = widgetToImage(event->pos());
    emit clickedImage(px.x, px.y);
  }
}

void ArenaView::wheelEvent(QWheelEvent* event) {
  zoom_ = std::clamp(zoom_ * (event->angleDelta().y() > 0 ? 1.15 : 1.0 / 1.15), 0.5, 6.0);
  update();
}

}  // namespace morepucks::gui
