// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <QComboBox>
#include <QGroupBox>
#include <QLabel>
#include <QPushButton>
#include <QWidget>

#include <nlohmann/json.hpp>

#include "morepucks/app/experiment.hpp"
#include "morepucks/control/feedback_linearization.hpp"
#include "morepucks/model/snapshot.hpp"

#include "param_form.hpp"

namespace morepucks::gui {

/// The widgets of one virtual robot: communication (port, link state, round-trip time), odometry
/// (marker, pose, visibility) and control (function and its parameter form, applied while running).
class RobotPanel : public QWidget {
  Q_OBJECT

 public:
  explicit RobotPanel(QWidget* parent = nullptr);
  void setRobot(const app::ExperimentRobot& robot);
  void clearRobot();
  void updateLink(const nlohmann::json& link);
  void updatePose(const RobotObservation* observation, const std::string& gate);
  ParamForm* form() { return form_; }
  QComboBox* controllerBox() { return controller_; }
  QPushButton* applyButton() { return apply_; }
  RobotId robot() const { return robot_; }
  /// Serial devices present: /dev/rfcomm*, /dev/ttyUSB*, /dev/ttyACM*, pseudo-terminals.
  static QStringList serialDevices();

 signals:
  void applyController(RobotId id, std::string name, control::ParamSet params);
  /// Manual jog: wheel speeds (steps/s), or nothing to hand the robot back to its controller.
  void jog(RobotId id, std::optional<control::WheelSpeeds> wheels);
  void connectRequested(RobotId id, std::string port);
  void disconnectRequested(RobotId id);

 private:
  RobotId robot_{-1};
  QLabel* title_;
  QComboBox* port_;
  QLabel* link_;
  QLabel* pose_;
  QComboBox* controller_;
  ParamForm* form_;
  QPushButton* apply_;
};

}  // namespace morepucks::gui
