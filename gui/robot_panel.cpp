// SPDX-License-Identifier: GPL-3.0-or-later
#include "robot_panel.hpp"

#include <QDir>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QVBoxLayout>
#include <cmath>

#include "morepucks/control/registry.hpp"

namespace morepucks::gui {

RobotPanel::RobotPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  title_ = new QLabel("No robot selected");
  title_->setStyleSheet("font-weight: bold");
  layout->addWidget(title_);

  auto* comm = new QGroupBox("Communication");
  auto* cl = new QFormLayout(comm);
  port_ = new QComboBox;
  port_->setEditable(true);
  port_->setToolTip("serial device of the robot (type one, or pick a device present)");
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
  layout->addWidget(comm);

  auto* odo = new QGroupBox("Odometry (marker)");
  auto* ol = new QFormLayout(odo);
  pose_ = new QLabel("-");
  pose_->setWordWrap(true);
  ol->addRow("Pose", pose_);
  layout->addWidget(odo);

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
  layout->addWidget(ctl);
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
  setEnabled(true);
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
  link_->setText(QString("%1, RTT %2 ms (p99 %3), %4 motor writes, %5 timeouts")
                     .arg(QString::fromStdString(link.value("state", "?")))
                     .arg(link.value("rtt_mean_ms", 0.0), 0, 'f', 1)
                     .arg(link.value("rtt_p99_ms", 0.0), 0, 'f', 1)
                     .arg(link.value("motor_writes", 0))
                     .arg(link.value("timeouts", 0)));
}

void RobotPanel::updatePose(const RobotObservation* o, const std::string& gate) {
  if (o == nullptr || !o->visible) {
    pose_->setText(QString("not visible; gate: %1").arg(QString::fromStdString(gate)));
    return;
  }
  pose_->setText(QString("x %1 m, y %2 m, θ %3°; gate: %4")
                     .arg(o->pose.x_m, 0, 'f', 3)
                     .arg(o->pose.y_m, 0, 'f', 3)
                     .arg(o->pose.theta_rad * 180.0 / M_PI, 0, 'f', 1)
                     .arg(QString::fromStdString(gate)));
}

}  // namespace morepucks::gui
