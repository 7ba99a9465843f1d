// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <QComboBox>
#include <QGroupBox>
#include <QImage>
#include <QLabel>
#include <QPushButton>
#include <QWidget>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/app/experiment.hpp"
#include "morepucks/control/feedback_linearization.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/vision/marker_preview.hpp"
#include "morepucks/vision/tracker.hpp"

#include "param_form.hpp"

namespace morepucks::gui {

/// The widgets of one virtual robot: communication (port, link state, round-trip time, jog),
/// odometry (its marker colour, the match mask and measured triangle, the pose) and control (function
/// and its parameter form, applied while running). Each widget is added or removed per robot.
class RobotPanel : public QWidget {
  Q_OBJECT

 public:
  explicit RobotPanel(QWidget* parent = nullptr);
  void setRobot(const app::ExperimentRobot& robot);
  void clearRobot();
  void updateLink(const nlohmann::json& link);
  void updatePose(const RobotObservation* observation, const std::string& gate);
  /// The tracker's view of the robot: its adapted colour and lighting gain, and whether it is lost
  /// (robot_lost) or its colour drifted (colour_drift), with what to do.
  void updateTracking(const vision::TrackedRobot& tracked);
  QString trackingText() const { return tracking_->text(); }
  /// The pose line: position, heading, its source (camera, fused, predicted with its uncertainty) and gate.
  QString poseText() const;
  /// The odometry widget's picture: the image around the marker, matched pixels tinted, the
  /// measured triangle drawn. nullopt: the robot was never seen.
  void updatePreview(const std::optional<vision::MarkerPreview>& preview);
  /// The marker colour (mean and std RGB) the robot is linked to.
  void setColour(const vision::ColorModel& colour);
  /// Shows exactly these widgets.
  void setWidgets(const std::vector<app::WidgetKind>& widgets);
  std::vector<app::WidgetKind> widgets() const;
  bool odometryShown() const;
  /// The last preview picture (for tests and the user guide).
  const QImage& previewImage() const { return preview_image_; }
  int previewMatchedPixels() const { return preview_matched_; }
  /// The communication widget's link line (state, RTT, writes, timeouts, battery, last error).
  QString linkText() const { return link_->text(); }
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
  /// The next click on the live view should sample this robot's marker colour.
  void sampleColourRequested(RobotId id);
  /// The user added or removed one of this robot's widgets.
  void widgetsChanged(RobotId id, std::vector<app::WidgetKind> widgets);

 private:
  QGroupBox* buildCommunication();  ///< port, link state, connect / disconnect, jog
  QGroupBox* buildOdometry();       ///< marker colour, match preview, pose, tracking state
  QGroupBox* buildControl();        ///< controller choice and its parameter form
  RobotId robot_{-1};
  QLabel* title_;
  QComboBox* port_;
  QLabel* link_;
  QLabel* pose_;
  QLabel* tracking_;
  QLabel* colour_;
  QLabel* preview_;
  QLabel* preview_text_;
  QImage preview_image_;
  int preview_matched_ = 0;
  std::map<app::WidgetKind, QGroupBox*> groups_;
  std::map<app::WidgetKind, QPushButton*> toggles_;
  QComboBox* controller_;
  ParamForm* form_;
  QPushButton* apply_;
};

}  // namespace morepucks::gui
