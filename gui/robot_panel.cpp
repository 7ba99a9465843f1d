// SPDX-License-Identifier: GPL-3.0-or-later
#include "robot_panel.hpp"

#include <QDir>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QPainter>
#include <QPixmap>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "morepucks/control/registry.hpp"

namespace morepucks::gui {

RobotPanel::RobotPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  title_ = new QLabel("No robot selected");
  title_->setStyleSheet("font-weight: bold");
  layout->addWidget(title_);

  auto* widget_row = new QHBoxLayout;
  widget_row->addWidget(new QLabel("Widgets:"));
  for (const app::WidgetKind kind : app::kWidgetKinds) {
    auto* toggle = new QPushButton(QString(app::toString(kind)));
    toggle->setCheckable(true);
    toggle->setChecked(true);
    toggle->setToolTip("add or remove this robot's widget");
    toggle->setObjectName(QString("widget-toggle-") + app::toString(kind));
    widget_row->addWidget(toggle);
    toggles_[kind] = toggle;
    connect(toggle, &QPushButton::toggled, this, [this, kind](bool on) {
      groups_[kind]->setVisible(on);
      emit widgetsChanged(robot_, widgets());
    });
  }
  widget_row->addStretch(1);
  layout->addLayout(widget_row);

  auto* comm = buildCommunication();
  auto* odo = buildOdometry();
  auto* ctl = buildControl();
  for (QGroupBox* group : {comm, odo, ctl}) {
    layout->addWidget(group);
  }
  groups_ = {{app::WidgetKind::communication, comm}, {app::WidgetKind::odometry, odo}, {app::WidgetKind::control, ctl}};
  layout->addStretch(1);

  connect(controller_, &QComboBox::currentTextChanged, this, [this](const QString& name) {
    if (const auto* info = control::ControllerRegistry::instance().find(name.toStdString())) {
      form_->setController(*info);
    }
  });
  connect(form_, &ParamForm::validityChanged, apply_, &QPushButton::setEnabled);
  connect(apply_, &QPushButton::clicked, this, [this]() {
    if (auto values = form_->values()) {
      emit applyController(robot_, controller_->currentText().toStdString(), *values);
    }
  });
  setEnabled(false);
}

QGroupBox* RobotPanel::buildCommunication() {
  auto* comm = new QGroupBox("Communication");
  auto* cl = new QFormLayout(comm);
  port_ = new QComboBox;
  port_->setEditable(true);
  port_->setToolTip(
      "serial device of the robot, or tcp://HOST[:PORT] for an e-puck 2 on Wi-Fi (type one, or pick a device present)");
  link_ = new QLabel("-");
  link_->setWordWrap(true);
  cl->addRow("Port", port_);
  cl->addRow("Link", link_);
  auto* link_buttons = new QHBoxLayout;
  auto* connect_button = new QPushButton("Connect");
  auto* disconnect_button = new QPushButton("Disconnect");
  link_buttons->addWidget(connect_button);
  link_buttons->addWidget(disconnect_button);
  cl->addRow("", link_buttons);
  connect(connect_button, &QPushButton::clicked, this,
          [this]() { emit connectRequested(robot_, port_->currentText().toStdString()); });
  connect(disconnect_button, &QPushButton::clicked, this, [this]() { emit disconnectRequested(robot_); });
  auto* jog_grid = new QGridLayout;
  const struct {
    const char* label;
    int row, col;
    double l, r;
  } buttons[] = {{"▲", 0, 1, 300, 300},
                 {"◀", 1, 0, -200, 200},
                 {"■ stop", 1, 1, 0, 0},
                 {"▶", 1, 2, 200, -200},
                 {"▼", 2, 1, -300, -300}};
  for (const auto& b : buttons) {
    auto* button = new QPushButton(b.label);
    const double l = b.l;
    const double r = b.r;
    connect(button, &QPushButton::pressed, this, [this, l, r]() { emit jog(robot_, control::WheelSpeeds{l, r}); });
    if (l != 0 || r != 0) {
      connect(button, &QPushButton::released, this, [this]() { emit jog(robot_, control::WheelSpeeds{0, 0}); });
    }
    jog_grid->addWidget(button, b.row, b.col);
  }
  auto* automatic = new QPushButton("controller drives");
  connect(automatic, &QPushButton::clicked, this, [this]() { emit jog(robot_, std::nullopt); });
  jog_grid->addWidget(automatic, 2, 2);
  cl->addRow("Jog", jog_grid);
  return comm;
}

QGroupBox* RobotPanel::buildOdometry() {
  auto* odo = new QGroupBox("Odometry (marker)");
  auto* ol = new QFormLayout(odo);
  colour_ = new QLabel("-");
  colour_->setWordWrap(true);
  auto* sample = new QPushButton("Sample colour: click the marker in the live view");
  connect(sample, &QPushButton::clicked, this, [this]() { emit sampleColourRequested(robot_); });
  ol->addRow("Colour", colour_);
  ol->addRow("", sample);
  preview_ = new QLabel;
  preview_->setFixedSize(160, 160);
  preview_->setAlignment(Qt::AlignCenter);
  preview_->setStyleSheet("background: #202020");
  preview_->setToolTip(
      "the image around the marker; magenta: pixels matching this robot's colour; "
      "green: the triangle of the measured pose");
  preview_text_ = new QLabel("-");
  ol->addRow("Match", preview_);
  ol->addRow("", preview_text_);
  pose_ = new QLabel("-");
  pose_->setWordWrap(true);
  ol->addRow("Pose", pose_);
  tracking_ = new QLabel("-");
  tracking_->setWordWrap(true);
  tracking_->setToolTip("the colour the tracker looks for now: the calibrated colour times the robot's lighting gain");
  ol->addRow("Tracking", tracking_);
  return odo;
}

QGroupBox* RobotPanel::buildControl() {
  auto* ctl = new QGroupBox("Control");
  auto* vl = new QVBoxLayout(ctl);
  controller_ = new QComboBox;
  for (const auto& name : control::ControllerRegistry::instance().names()) {
    controller_->addItem(QString::fromStdString(name));
  }
  vl->addWidget(controller_);
  form_ = new ParamForm;
  vl->addWidget(form_);
  apply_ = new QPushButton("Apply while running");
  vl->addWidget(apply_);
  return ctl;
}

void RobotPanel::setRobot(const app::ExperimentRobot& robot) {
  robot_ = robot.id;
  title_->setText(QString("Robot %1: %2").arg(robot.id.value).arg(QString::fromStdString(robot.name)));
  port_->clear();
  port_->addItem(QString::fromStdString(robot.port));
  for (const QString& dev : serialDevices()) {
    if (dev.toStdString() != robot.port) {
      port_->addItem(dev);
    }
  }
  port_->setCurrentIndex(0);
  {
    const QSignalBlocker block(controller_);
    controller_->setCurrentText(QString::fromStdString(robot.controller));
  }
  if (const auto* info = control::ControllerRegistry::instance().find(robot.controller)) {
    form_->setController(*info, &robot.params);
  }
  setWidgets(robot.widgets);
  preview_->clear();
  preview_text_->setText("-");
  setEnabled(true);
}

void RobotPanel::setWidgets(const std::vector<app::WidgetKind>& widgets) {
  for (auto& [kind, toggle] : toggles_) {
    const bool on = std::find(widgets.begin(), widgets.end(), kind) != widgets.end();
    const QSignalBlocker block(toggle);
    toggle->setChecked(on);
    groups_[kind]->setVisible(on);
  }
}

std::vector<app::WidgetKind> RobotPanel::widgets() const {
  std::vector<app::WidgetKind> out;
  for (const app::WidgetKind kind : app::kWidgetKinds) {
    if (toggles_.at(kind)->isChecked()) {
      out.push_back(kind);
    }
  }
  return out;
}

bool RobotPanel::odometryShown() const {
  return robot_.value >= 0 && toggles_.at(app::WidgetKind::odometry)->isChecked();
}

void RobotPanel::setColour(const vision::ColorModel& c) {
  const QColor colour(static_cast<int>(std::clamp(c.mean[0], 0.0, 255.0)),
                      static_cast<int>(std::clamp(c.mean[1], 0.0, 255.0)),
                      static_cast<int>(std::clamp(c.mean[2], 0.0, 255.0)));
  colour_->setText(QString("<span style='background:%1'>&nbsp;&nbsp;&nbsp;&nbsp;</span> RGB mean (%2, %3, %4), std "
                           "(%5, %6, %7)")
                       .arg(colour.name())
                       .arg(c.mean[0], 0, 'f', 0)
                       .arg(c.mean[1], 0, 'f', 0)
                       .arg(c.mean[2], 0, 'f', 0)
                       .arg(c.std[0], 0, 'f', 1)
                       .arg(c.std[1], 0, 'f', 1)
                       .arg(c.std[2], 0, 'f', 1));
}

void RobotPanel::updatePreview(const std::optional<vision::MarkerPreview>& p) {
  if (!p || p->image.empty()) {
    preview_->setText("never seen");
    preview_text_->setText("-");
    preview_matched_ = 0;
    return;
  }
  // Frame pixels, matched ones tinted magenta, then scaled up with the triangle on top.
  QImage img(p->image.cols, p->image.rows, QImage::Format_RGB888);
  for (int y = 0; y < p->image.rows; ++y) {
    const std::uint8_t* src = p->image.ptr<std::uint8_t>(y);
    const std::uint8_t* m = p->mask.ptr<std::uint8_t>(y);
    std::uint8_t* dst = img.scanLine(y);
    for (std::ptrdiff_t x = 0; x < p->image.cols; ++x) {
      const int b = src[3 * x];
      const int g = src[3 * x + 1];
      const int r = src[3 * x + 2];
      if (m[x] != 0) {
        dst[3 * x] = static_cast<std::uint8_t>((r + 255) / 2);
        dst[3 * x + 1] = static_cast<std::uint8_t>(g / 3);
        dst[3 * x + 2] = static_cast<std::uint8_t>((b + 255) / 2);
      } else {
        dst[3 * x] = static_cast<std::uint8_t>(r);
        dst[3 * x + 1] = static_cast<std::uint8_t>(g);
        dst[3 * x + 2] = static_cast<std::uint8_t>(b);
      }
    }
  }
  const int scale = std::max(1, 156 / std::max(img.width(), img.height()));
  QImage big = img.scaled(img.width() * scale, img.height() * scale, Qt::KeepAspectRatio, Qt::FastTransformation);
  if (p->triangle_px) {
    QPainter painter(&big);
    painter.setRenderHint(QPainter::Antialiasing);
    painter.setPen(QPen(QColor(0, 230, 0), 2));
    QPolygonF poly;
    for (const Vec2& v : *p->triangle_px) {
      poly << QPointF((v.x + 0.5) * scale, (v.y + 0.5) * scale);
    }
    painter.drawPolygon(poly);
    if (p->barycentre_px) {
      painter.drawEllipse(QPointF((p->barycentre_px->x + 0.5) * scale, (p->barycentre_px->y + 0.5) * scale), 3, 3);
    }
  }
  preview_image_ = big;
  preview_matched_ = p->matched_px;
  preview_->setPixmap(QPixmap::fromImage(big));
  preview_text_->setText(QString("%1 matching pixels%2")
                             .arg(p->matched_px)
                             .arg(p->triangle_px ? "; triangle of the measured pose" : "; not visible now"));
}

QStringList RobotPanel::serialDevices() {
  QStringList out;
  for (const char* pattern : {"rfcomm*", "ttyUSB*", "ttyACM*"}) {
    for (const QString& name : QDir("/dev").entryList({QString(pattern)}, QDir::System | QDir::Files)) {
      out << "/dev/" + name;
    }
  }
  for (const QString& name : QDir("/dev/pts").entryList(QDir::System | QDir::Files)) {
    if (name != "ptmx") {
      out << "/dev/pts/" + name;
    }
  }
  return out;
}

void RobotPanel::clearRobot() {
  robot_ = RobotId{-1};
  title_->setText("No robot selected");
  setEnabled(false);
}

void RobotPanel::updateLink(const nlohmann::json& link) {
  if (link.is_null()) {
    link_->setText("no link");
    return;
  }
  QString text = QString("%1, RTT %2 ms (p99 %3), %4 motor writes, %5 timeouts; battery %6")
                     .arg(QString::fromStdString(link.value("state", "?")))
                     .arg(link.value("rtt_mean_ms", 0.0), 0, 'f', 1)
                     .arg(link.value("rtt_p99_ms", 0.0), 0, 'f', 1)
                     .arg(link.value("motor_writes", 0))
                     .arg(link.value("timeouts", 0))
                     .arg(QString::fromStdString(link.value("battery", std::string("not read yet"))));
  const std::string error = link.value("last_error", std::string());
  if (!error.empty()) {
    text += "\nlast error: " + QString::fromStdString(error);
  }
  link_->setText(text);
}

QString RobotPanel::poseText() const {
  return pose_->text();
}

void RobotPanel::updatePose(const RobotObservation* o, const std::string& gate) {
  if (o == nullptr || !o->hasPose()) {
    pose_->setText(QString("not visible; gate: %1").arg(QString::fromStdString(gate)));
    return;
  }
  // Where the pose comes from: the camera, the estimator corrected by it, or the wheels alone.
  const QString source = o->source == PoseSource::camera
                             ? QString("camera")
                             : QString("%1 ± %2 mm")
                                   .arg(o->source == PoseSource::fused ? "fused" : "PREDICTED (unseen)")
                                   .arg(o->pos_std_m * 1000.0, 0, 'f', 1);
  pose_->setText(QString("x %1 m, y %2 m, θ %3° (%4); gate: %5")
                     .arg(o->pose.x_m, 0, 'f', 3)
                     .arg(o->pose.y_m, 0, 'f', 3)
                     .arg(o->pose.theta_rad * 180.0 / M_PI, 0, 'f', 1)
                     .arg(source, QString::fromStdString(gate)));
}

void RobotPanel::updateTracking(const vision::TrackedRobot& t) {
  const auto channel = [](double v) { return static_cast<int>(std::clamp(v, 0.0, 255.0)); };
  const QColor adapted(channel(t.adapted_colour[0]), channel(t.adapted_colour[1]), channel(t.adapted_colour[2]));
  QString text = QString("<span style='background:%1'>&nbsp;&nbsp;&nbsp;&nbsp;</span> adapted colour, lighting gain %2")
                     .arg(adapted.name())
                     .arg(t.lighting_gain, 0, 'f', 2);
  if (t.lost) {
    text +=
        "<br><b style='color:#d02020'>LOST</b>: not seen for longer than the lost time; check its marker or "
        "recalibrate its colour";
  } else if (t.drifted) {
    text += "<br><b style='color:#d08000'>colour drifted</b> beyond the limit: recalibrate it under the current light";
  }
  tracking_->setText(text);
}

}  // namespace morepucks::gui
