// SPDX-License-Identifier: GPL-3.0-or-later
// MainWindow's calibration: clicks on the live view that sample a marker colour or set the arena
// corners, and the camera settings; each change goes to the experiment editor, then to the tracker
// or the camera.
#include <QMessageBox>
#include <QStatusBar>
#include <filesystem>

#include "morepucks/app/odometry_calibration.hpp"
#include "morepucks/log/atomic_file.hpp"
#include "morepucks/vision/color_calibration.hpp"

#include "camera_dialog.hpp"
#include "main_window.hpp"

namespace morepucks::gui {

void MainWindow::startColourSampling() {
  if (panel_->robot().value < 0) {
    statusBar()->showMessage("select a robot first, then click its marker in the live view", 5000);
    return;
  }
  click_mode_ = ClickMode::sample_colour;
  statusBar()->showMessage(QString("click the marker of robot %1").arg(panel_->robot().value), 10000);
}

void MainWindow::samplingFor(RobotId id) {
  selectRobot(id.value);
  startColourSampling();
}

void MainWindow::startCornerCalibration() {
  click_mode_ = ClickMode::corners;
  corner_clicks_.clear();
  statusBar()->showMessage("click the arena corner (0,0) (then (W,0), (W,H), (0,H))", 20000);
}

void MainWindow::onImageClicked(double x_px, double y_px) {
  if (click_mode_ == ClickMode::sample_colour) {
    click_mode_ = ClickMode::none;
    sampleColourAt(x_px, y_px);
  } else if (click_mode_ == ClickMode::corners) {
    addCornerClick(x_px, y_px);
  }
}

void MainWindow::sampleColourAt(double x_px, double y_px) {
  cv::Mat frame;
  {
    std::lock_guard<std::mutex> lock(frame_mutex_);
    frame = last_frame_.clone();
  }
  const RobotId robot = panel_->robot();
  if (frame.empty() || editor_.experiment().vision.indexOf(robot) < 0) {
    statusBar()->showMessage("no frame yet, or the robot has no colour entry", 5000);
    return;
  }
  const vision::ColorModel m = vision::sampleColor(frame, {x_px, y_px}, 6.0);
  editor_.setColour(robot, m);
  QString text = QString("robot %1 colour: mean RGB (%2, %3, %4), std (%5, %6, %7)")
                     .arg(robot.value)
                     .arg(m.mean[0], 0, 'f', 1)
                     .arg(m.mean[1], 0, 'f', 1)
                     .arg(m.mean[2], 0, 'f', 1)
                     .arg(m.std[0], 0, 'f', 1)
                     .arg(m.std[1], 0, 'f', 1)
                     .arg(m.std[2], 0, 'f', 1);
  for (const auto& c : vision::findColorConflicts(editor_.experiment().vision)) {
    if (c.a == robot || c.b == robot) {
      text += "; WARNING: " + QString::fromStdString(c.message);
    }
  }
  panel_->setColour(m);
  applyVisionConfig(text);
}

void MainWindow::addCornerClick(double x_px, double y_px) {
  corner_clicks_.push_back({x_px, y_px});
  static const char* kNames[] = {"(0,0)", "(W,0)", "(W,H)", "(0,H)"};
  if (corner_clicks_.size() < 4) {
    statusBar()->showMessage(QString("click the arena corner %1").arg(kNames[corner_clicks_.size()]), 20000);
    return;
  }
  click_mode_ = ClickMode::none;
  try {
    editor_.setImageCorners({corner_clicks_[0], corner_clicks_[1], corner_clicks_[2], corner_clicks_[3]});
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Calibration not applied", e.what());
    return;
  }
  applyVisionConfig("arena corners set");
}

void MainWindow::applyVisionConfig(const QString& what) {
  view_->setVisionConfig(editor_.experiment().vision);
  try {
    if (runtime_->state() != app::RuntimeState::stopped) {
      runtime_->setVisionConfig(editor_.experiment().vision);
    }
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Calibration not applied", e.what());
    return;
  }
  statusBar()->showMessage(what + " (the tracker uses it now; save the experiment to keep it)", 15000);
}

std::optional<std::map<RobotId, app::WheelCalibration>> MainWindow::measureWheelsOfLastRun() {
  if (runtime_->state() != app::RuntimeState::stopped) {
    statusBar()->showMessage("the wheels are calibrated from a finished run: Stop it first", 5000);
    return std::nullopt;
  }
  const std::string dir = runtime_->outputDir();
  try {
    auto result = app::calibrateRun(dir);
    log::writeFileAtomically((std::filesystem::path(dir) / "odometry-calibration.json").string(),
                             app::calibrationToJson(result, {}).dump(2) + "\n");
    return result;
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Wheel calibration", e.what());
    return std::nullopt;
  }
}

int MainWindow::useWheelCalibration(const std::map<RobotId, app::WheelCalibration>& result) {
  int applied = 0;
  for (const auto& [id, c] : result) {
    try {
      if (c.wheel_diameter_m && c.axle_length_m && editor_.setWheels(id, *c.wheel_diameter_m, *c.axle_length_m)) {
        ++applied;
      }
    } catch (const std::exception& e) {  // a measurement no e-puck has: say so, keep the others
      QMessageBox::warning(this, "Wheel calibration", QString("robot %1: %2").arg(id.value).arg(e.what()));
    }
  }
  return applied;
}

void MainWindow::calibrateOdometryFromRun() {
  const auto result = measureWheelsOfLastRun();
  if (!result) {
    return;
  }
  QStringList lines;
  for (const auto& [id, c] : *result) {
    const QString wheel =
        c.wheel_diameter_m ? QString("%1 mm").arg(*c.wheel_diameter_m * 1000.0, 0, 'f', 2) : "not enough motion";
    const QString axle =
        c.axle_length_m ? QString("%1 mm").arg(*c.axle_length_m * 1000.0, 0, 'f', 2) : "not enough turning";
    lines << QString("robot %1: wheel %2, axle %3 (%4 windows, %5 m)")
                 .arg(id.value)
                 .arg(wheel, axle)
                 .arg(c.windows)
                 .arg(c.distance_m, 0, 'f', 2);
  }
  if (lines.isEmpty()) {
    QMessageBox::information(this, "Wheel calibration", "No robot of this run reported its step counters.");
    return;
  }
  const auto answer = QMessageBox::question(
      this, "Wheel calibration",
      lines.join("\n") + "\n\nWritten to odometry-calibration.json. Use these for the experiment's robots?");
  if (answer == QMessageBox::Yes) {
    const int applied = useWheelCalibration(*result);
    statusBar()->showMessage(QString("wheel geometry of %1 robot(s) set: save the experiment to keep it").arg(applied),
                             8000);
  }
}

void MainWindow::openCameraSettings() {
  using Mode = CameraDialog::Mode;
  const bool started = runtime_->state() != app::RuntimeState::ready;
  const app::Experiment& e = editor_.experiment();
  const Mode mode = e.source != app::SourceKind::camera ? Mode::not_a_camera
                    : started                           ? Mode::running_camera
                                                        : Mode::before_start;
  auto* dialog = new CameraDialog(e.camera, mode, this);
  dialog->setAttribute(Qt::WA_DeleteOnClose);
  dialog->showReport(runtime_->cameraReport());
  connect(dialog, &CameraDialog::applyRequested, this, [this, dialog](const vision::CameraSettings& settings) {
    applyCameraSettings(settings);
    // The capture thread applies the change before its next frame; show what the camera says then.
    QTimer::singleShot(300, dialog, [this, dialog]() { dialog->showReport(runtime_->cameraReport()); });
  });
  dialog->show();
}

bool MainWindow::applyCameraSettings(const vision::CameraSettings& settings) {
  const app::Experiment& e = editor_.experiment();
  if (e.source != app::SourceKind::camera) {
    statusBar()->showMessage("the source is not a camera: nothing to set", 5000);
    return false;
  }
  const bool started = runtime_->state() != app::RuntimeState::ready;
  vision::CameraSettings next = settings;
  if (started) {  // only what can change between two frames
    next.device = e.camera.device;
    next.width_px = e.camera.width_px;
    next.height_px = e.camera.height_px;
    next.fps = e.camera.fps;
    next.fourcc = e.camera.fourcc;
  }
  if (next.width_px != e.vision.camera.width_px || next.height_px != e.vision.camera.height_px) {
    QMessageBox::warning(this, "Resolution",
                         QString("The vision config is calibrated for %1 × %2 px; frames of another size are refused "
                                 "at Start. Recalibrate the arena corners for the new resolution.")
                             .arg(e.vision.camera.width_px)
                             .arg(e.vision.camera.height_px));
  }
  editor_.setCameraSettings(next);
  if (started) {
    return runtime_->applyCameraImageSettings(vision::imageSettingsOf(next));
  }
  return runtime_->setCameraSettings(next);  // Start opens the camera with them
}

}  // namespace morepucks::gui
