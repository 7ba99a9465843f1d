// SPDX-License-Identifier: GPL-3.0-or-later
// MainWindow's lifetime and its thread bridge to the runtime: construction, the runtime callbacks
// marshalled to the GUI thread (frames dropped when the view is behind), the run controls and the
// output folder, which replaces the unstarted runtime.
#include "main_window.hpp"

#include <QCloseEvent>
#include <QMessageBox>
#include <QSettings>
#include <QStatusBar>
#include <filesystem>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "morepucks/log/output_dir.hpp"

namespace morepucks::gui {

MainWindow::MainWindow(app::Experiment experiment, std::string out_dir, QWidget* parent)
    : QMainWindow(parent), editor_(std::move(experiment)) {
  if (out_dir.empty()) {
    out_dir = log::createUniqueRunDir("runs", editor_.experiment().name);
    out_dir_made_here_ = true;
  }
  runtime_ = std::make_unique<app::Runtime>(editor_.experiment(), out_dir);
  buildUi();
  attachRuntime();
  connect(&status_timer_, &QTimer::timeout, this, &MainWindow::onStatusTick);
  status_timer_.start(500);
  connect(&plot_timer_, &QTimer::timeout, this, &MainWindow::onPlotTick);
  plot_timer_.start(250);
  connect(&preview_timer_, &QTimer::timeout, this, &MainWindow::onPreviewTick);
  preview_timer_.start(200);
}

void MainWindow::attachRuntime() {
  // Runtime callbacks come from worker threads: convert there, show here, drop what the view cannot take.
  runtime_->onFrame([this](const cv::Mat& bgr, Timestamp /*stamp*/) {
    {
      std::lock_guard<std::mutex> lock(frame_mutex_);
      bgr.copyTo(last_frame_);  // for colour sampling by click and the odometry preview
    }
    if (frame_pending_.exchange(true)) {
      ++frames_dropped_;
      return;
    }
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    QImage image(rgb.data, rgb.cols, rgb.rows, static_cast<int>(rgb.step), QImage::Format_RGB888);
    QImage copy = image.copy();  // QImage, never QPixmap, off the GUI thread
    QMetaObject::invokeMethod(
        this,
        [this, copy]() {
          view_->setFrame(copy);
          frame_pending_ = false;
        },
        Qt::QueuedConnection);
  });
  runtime_->onSnapshot([this](const WorldSnapshot& s) {
    QMetaObject::invokeMethod(
        this, [this, s]() { onSnapshot(s); }, Qt::QueuedConnection);
  });
  runtime_->onControl([this](const app::ControlReport& r) {
    std::lock_guard<std::mutex> lock(reports_mutex_);
    reports_.push_back(r);
    while (reports_.size() > 64) {
      reports_.pop_front();  // the GUI fell behind: plot the most recent steps
    }
  });
  runtime_->onEvent([this](const app::RuntimeEvent& e) {
    std::lock_guard<std::mutex> lock(gates_mutex_);
    if (e.kind == EventKind::safety_stop) {
      gates_[e.robot.value] = e.reason;
    } else if (e.kind == EventKind::safety_clear || e.kind == EventKind::resumed) {
      gates_[e.robot.value] = "none";
    } else if (e.kind == EventKind::halted) {
      gates_[e.robot.value] = "halted";
    } else if (e.kind == EventKind::wheel_slip) {
      slips_[e.robot.value] = fmt::format("{:.1f} cm", std::stod(e.reason) * 100.0);
    } else if (e.kind == EventKind::wheel_slip_cleared) {
      slips_.erase(e.robot.value);
    }
  });
  folder_->setText(QString("  records: %1").arg(QString::fromStdString(runtime_->outputDir())));
  if (record_ != nullptr) {
    runtime_->setRecordVideo(record_->isChecked(), true);
    editor_.setRecordVideo(record_->isChecked(), true);
  }
}

std::map<int, std::string> MainWindow::gates() const {
  std::lock_guard<std::mutex> lock(gates_mutex_);
  return gates_;
}

std::map<int, std::string> MainWindow::slips() const {
  std::lock_guard<std::mutex> lock(gates_mutex_);
  return slips_;
}

MainWindow::~MainWindow() {
  status_timer_.stop();
  plot_timer_.stop();
  preview_timer_.stop();
  runtime_->stop();
}

void MainWindow::closeEvent(QCloseEvent* event) {
  QSettings settings;
  settings.setValue("window/geometry", saveGeometry());
  settings.setValue("window/state", saveState());
  QMainWindow::closeEvent(event);
}

void MainWindow::startExperiment() {
  if (runtime_->state() != app::RuntimeState::ready) {
    return;
  }
  try {
    runtime_->start(editor_.experiment());  // experiment.json: the setup as edited until now
  } catch (const std::exception& e) {
    QMessageBox::critical(this, "Cannot start", e.what());
  }
}

void MainWindow::togglePause() {
  if (runtime_->state() == app::RuntimeState::running) {
    runtime_->pause();
  } else if (runtime_->state() == app::RuntimeState::paused) {
    runtime_->resume();
  }
}

void MainWindow::stopExperiment() {
  runtime_->stop();
  statusBar()->showMessage("stopped; Calibration > Wheels from the last run measures each robot's wheels", 10000);
}

void MainWindow::emergencyStop() {
  runtime_->emergencyStop();
  statusBar()->showMessage("EMERGENCY STOP: every robot stopped (Pause / resume to continue)", 10000);
}

bool MainWindow::setOutputFolder(const QString& dir) {
  if (runtime_->state() != app::RuntimeState::ready) {
    statusBar()->showMessage("the output folder is chosen before Start", 5000);
    return false;
  }
  const std::string previous = runtime_->outputDir();
  std::unique_ptr<app::Runtime> next;
  try {
    next = std::make_unique<app::Runtime>(editor_.experiment(), dir.toStdString());
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Cannot use this folder", e.what());
    return false;
  }
  runtime_ = std::move(next);  // the unstarted runtime goes; nothing ran in it
  if (out_dir_made_here_) {
    // The folder made for us at open holds nothing yet (experiment.json is written at Start).
    std::error_code ec;
    std::filesystem::remove(previous, ec);
  }
  out_dir_made_here_ = false;
  attachRuntime();
  refreshTree();
  statusBar()->showMessage("records go to " + dir, 5000);
  return true;
}

}  // namespace morepucks::gui
