// SPDX-License-Identifier: GPL-3.0-or-later
#include "main_window.hpp"

#include <QCheckBox>
#include <QCloseEvent>
#include <QDockWidget>
#include <QFile>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QMenuBar>
#include <QMessageBox>
#include <QPushButton>
#include <QScrollArea>
#include <QSettings>
#include <QShortcut>
#include <QStatusBar>
#include <QTextStream>
#include <QToolBar>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include <opencv2/imgproc.hpp>

#include "morepucks/log/output_dir.hpp"
#include "morepucks/model/epuck.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/vision/color_calibration.hpp"

#include "camera_dialog.hpp"
#include "plugin_settings.hpp"
#include "studies_window.hpp"

namespace morepucks::gui {

MainWindow::MainWindow(app::Experiment experiment, std::string out_dir, QWidget* parent)
    : QMainWindow(parent), experiment_(std::move(experiment)) {
  if (out_dir.empty()) {
    out_dir = log::createUniqueRunDir("runs", experiment_.name);
    out_dir_made_here_ = true;
  }
  runtime_ = std::make_unique<app::Runtime>(experiment_, out_dir);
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
    }
  });
  folder_->setText(QString("  records: %1").arg(QString::fromStdString(runtime_->outputDir())));
  if (record_ != nullptr) {
    runtime_->setRecordVideo(record_->isChecked(), true);
  }
}

MainWindow::~MainWindow() {
  status_timer_.stop();
  plot_timer_.stop();
  preview_timer_.stop();
  runtime_->stop();
}

void MainWindow::buildUi() {
  setWindowTitle(QString("MORE-pucks: %1").arg(QString::fromStdString(experiment_.name)));
  view_ =
      new ArenaView(experiment_.vision, experiment_.channel.sensing_range_m, experiment_.channel.communication_range_m);
  view_->setGeometry(experiment_.geometry);
  setCentralWidget(view_);

  auto* file = menuBar()->addMenu("&File");
  file->addAction(
      "&Open experiment...", this, [this]() { openExperiment(); }, QKeySequence::Open);
  file->addAction("&Save experiment as...", this, &MainWindow::saveExperimentAs, QKeySequence::SaveAs);
  auto* recent = file->addMenu("Recent experiments");
  connect(recent, &QMenu::aboutToShow, this, [this, recent]() {
    recent->clear();
    for (const QString& path : QSettings().value("recent").toStringList()) {
      recent->addAction(path, this, [this, path]() { openExperiment(path); });
    }
  });
  file->addSeparator();
  file->addAction("Output &folder...", this, [this]() {
    const QString dir = QFileDialog::getExistingDirectory(this, "Folder for this run's records", "runs");
    if (!dir.isEmpty()) setOutputFolder(dir);
  });
  file->addAction("&Plugin folders...", this, [this]() {
    const QStringList refusals = editPluginFolders(this);
    if (!refusals.isEmpty()) {
      QMessageBox::warning(this, "Plugin folders", refusals.join('\n'));
    }
  });
  file->addSeparator();
  file->addAction("&Studies...", this, [this]() {
    auto* w = new StudiesWindow;
    w->setAttribute(Qt::WA_DeleteOnClose);
    w->resize(1200, 850);
    w->show();
  });
  file->addAction("&Quit", this, &QWidget::close, QKeySequence::Quit);

  auto* calib = menuBar()->addMenu("&Calibration");
  calib->addAction("Sample the selected robot's marker colour (click it)", this, &MainWindow::startColourSampling);
  calib->addAction("Arena corners (click (0,0), (W,0), (W,H), (0,H))", this, &MainWindow::startCornerCalibration);
  calib->addAction("Camera settings...", this, &MainWindow::openCameraSettings);
  auto* plots = menuBar()->addMenu("&Plots");
  auto* pause_plot = plots->addAction("Pause plots");
  pause_plot->setCheckable(true);
  connect(pause_plot, &QAction::toggled, this, [this](bool on) { plots_->setPaused(on); });
  plots->addAction("Export PNG of the plot shown...", this, [this]() {
    const QString path = QFileDialog::getSaveFileName(this, "Export plot", "plot.png", "PNG (*.png)");
    if (!path.isEmpty()) plots_->exportPng(path);
  });
  plots->addAction("Export CSV...", this, [this]() {
    const QString path = QFileDialog::getSaveFileName(this, "Export plot data", "plot.csv", "CSV (*.csv)");
    if (!path.isEmpty()) exportPlotCsv(path);
  });

  auto* tools = addToolBar("Experiment");
  tools->setObjectName("experiment-toolbar");
  tools->addAction("Start", this, &MainWindow::startExperiment);
  tools->addAction("Pause / resume", this, &MainWindow::togglePause);
  tools->addAction("Stop", this, &MainWindow::stopExperiment);
  auto* estop = new QPushButton("EMERGENCY STOP (Space)");
  estop->setStyleSheet("background: #c62828; color: white; font-weight: bold; padding: 4px 12px");
  connect(estop, &QPushButton::clicked, this, &MainWindow::emergencyStop);
  tools->addWidget(estop);
  tools->addSeparator();
  record_ = new QCheckBox("Record video");
  record_->setChecked(experiment_.record.video);
  record_->setToolTip("video.avi with the tracked ids overlaid; choose before Start (CSV logs are always written)");
  connect(record_, &QCheckBox::toggled, this, [this](bool on) {
    if (!runtime_->setRecordVideo(on, true)) {
      const QSignalBlocker block(record_);
      record_->setChecked(!on);
      statusBar()->showMessage("video recording is chosen before Start", 4000);
    }
  });
  tools->addWidget(record_);
  folder_ = new QLabel;
  folder_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  tools->addWidget(folder_);
  auto* choose = new QPushButton("Folder...");
  choose->setToolTip("where this run's records go (before Start)");
  connect(choose, &QPushButton::clicked, this, [this]() {
    const QString dir = QFileDialog::getExistingDirectory(this, "Folder for this run's records", "runs");
    if (!dir.isEmpty()) setOutputFolder(dir);
  });
  tools->addWidget(choose);
  for (const auto key : {Qt::Key_Space, Qt::Key_Escape}) {
    auto* sc = new QShortcut(QKeySequence(key), this);
    sc->setContext(Qt::ApplicationShortcut);
    connect(sc, &QShortcut::activated, this, &MainWindow::emergencyStop);
  }

  auto* robots_dock = new QDockWidget("Virtual robots", this);
  robots_dock->setObjectName("robots-dock");
  auto* robots_widget = new QWidget;
  auto* rl = new QVBoxLayout(robots_widget);
  tree_ = new QTreeWidget;
  tree_->setHeaderLabels({"id", "name", "port", "controller", "state"});
  tree_->header()->setSectionResizeMode(QHeaderView::ResizeToContents);
  rl->addWidget(tree_);
  auto* buttons = new QHBoxLayout;
  auto* add = new QPushButton("Add robot");
  auto* remove = new QPushButton("Remove robot");
  buttons->addWidget(add);
  buttons->addWidget(remove);
  rl->addLayout(buttons);
  robots_dock->setWidget(robots_widget);
  addDockWidget(Qt::LeftDockWidgetArea, robots_dock);
  connect(add, &QPushButton::clicked, this, [this]() { addNextRobot(); });
  connect(remove, &QPushButton::clicked, this, [this]() { removeSelectedRobot(); });

  auto* panel_dock = new QDockWidget("Robot", this);
  panel_dock->setObjectName("robot-dock");
  panel_ = new RobotPanel;
  auto* panel_scroll = new QScrollArea;  // on a small screen the widgets scroll instead of overlapping
  panel_scroll->setWidgetResizable(true);
  panel_scroll->setWidget(panel_);
  panel_dock->setWidget(panel_scroll);
  addDockWidget(Qt::RightDockWidgetArea, panel_dock);
  connect(tree_, &QTreeWidget::currentItemChanged, this, [this](QTreeWidgetItem* item, QTreeWidgetItem*) {
    if (item != nullptr) {
      selectRobot(item->text(0).toInt());
    } else {
      panel_->clearRobot();
    }
  });
  connect(panel_, &RobotPanel::applyController, this, [this](RobotId id, std::string name, control::ParamSet params) {
    if (runtime_->setController(id, name, params)) {
      for (auto& r : experiment_.robots) {
        if (r.id == id) {
          r.controller = name;
          r.params = params;
        }
      }
      refreshTree();
      statusBar()->showMessage(QString("robot %1 now runs %2").arg(id.value).arg(QString::fromStdString(name)), 4000);
    }
  });

  connect(panel_, &RobotPanel::disconnectRequested, this, [this](RobotId id) { runtime_->disconnectRobot(id); });
  connect(panel_, &RobotPanel::connectRequested, this, [this](RobotId id, const std::string& port) {
    try {
      runtime_->connectRobot(id, port);
    } catch (const std::exception& e) {
      QMessageBox::warning(this, "Cannot connect", e.what());
    }
  });
  connect(panel_, &RobotPanel::jog, this,
          [this](RobotId id, std::optional<control::WheelSpeeds> wheels) { runtime_->jog(id, wheels); });
  connect(panel_, &RobotPanel::sampleColourRequested, this, [this](RobotId id) { samplingFor(id); });
  connect(panel_, &RobotPanel::widgetsChanged, this,
          [this](RobotId id, const std::vector<std::string>& widgets) { setRobotWidgets(id, widgets); });

  plots_ = new PlotPanel;
  auto* plot_dock = new QDockWidget("Plots", this);
  plot_dock->setObjectName("plot-dock");
  plot_dock->setWidget(plots_);
  addDockWidget(Qt::BottomDockWidgetArea, plot_dock);

  connect(view_, &ArenaView::clickedImage, this, &MainWindow::onImageClicked);
  status_ = new QLabel;
  mouse_ = new QLabel;
  statusBar()->addPermanentWidget(mouse_);
  statusBar()->addWidget(status_, 1);
  connect(view_, &ArenaView::mouseArena, this, [this](double x_m, double y_m) {
    mouse_->setText(QString("(%1, %2) m").arg(x_m, 0, 'f', 3).arg(y_m, 0, 'f', 3));
  });
  refreshTree();
  resize(1400, 900);
  // First layout (before any saved one): the live view gets the space, the docks what they need.
  resizeDocks({plot_dock}, {280}, Qt::Vertical);
  resizeDocks({robots_dock, panel_dock}, {260, 520}, Qt::Horizontal);
  QSettings settings;
  restoreGeometry(settings.value("window/geometry").toByteArray());
  restoreState(settings.value("window/state").toByteArray());
  if (!experiment_.source_file.empty()) {
    rememberRecent(QString::fromStdString(experiment_.source_file));
  }
}

void MainWindow::closeEvent(QCloseEvent* event) {
  QSettings settings;
  settings.setValue("window/geometry", saveGeometry());
  settings.setValue("window/state", saveState());
  QMainWindow::closeEvent(event);
}

void MainWindow::rememberRecent(const QString& path) {
  QSettings settings;
  QStringList list = settings.value("recent").toStringList();
  list.removeAll(path);
  list.prepend(path);
  while (list.size() > 8) {
    list.removeLast();
  }
  settings.setValue("recent", list);
}

app::Experiment MainWindow::currentSetup() const {
  app::Experiment current = experiment_;
  const auto ids = runtime_->robots();  // robots removed while running are gone from the setup
  current.robots.erase(std::remove_if(current.robots.begin(), current.robots.end(),
                                      [&](const app::ExperimentRobot& r) {
                                        return std::find(ids.begin(), ids.end(), r.id) == ids.end();
                                      }),
                       current.robots.end());
  return current;
}

bool MainWindow::saveExperimentTo(const QString& path) {
  app::Experiment current = currentSetup();
  try {
    app::saveExperiment(current, path.toStdString());
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Cannot save", e.what());
    return false;
  }
  rememberRecent(path);
  statusBar()->showMessage("saved " + path, 4000);
  return true;
}

void MainWindow::saveExperimentAs() {
  const QString path = QFileDialog::getSaveFileName(this, "Save experiment", "experiment.json", "Experiments (*.json)");
  if (!path.isEmpty()) {
    saveExperimentTo(path);
  }
}

void MainWindow::openExperiment(const QString& chosen) {
  const QString path = chosen.isEmpty()
                           ? QFileDialog::getOpenFileName(this, "Open experiment", QString(), "Experiments (*.json)")
                           : chosen;
  if (path.isEmpty()) {
    return;
  }
  try {
    auto* next = new MainWindow(app::loadExperiment(path.toStdString()), std::string());
    next->setAttribute(Qt::WA_DeleteOnClose);
    next->show();
    close();
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Cannot open experiment", e.what());
  }
}

void MainWindow::refreshTree() {
  const int selected = tree_->currentItem() != nullptr ? tree_->currentItem()->text(0).toInt() : -1;
  tree_->clear();
  const auto ids = runtime_->robots();
  for (const auto& r : experiment_.robots) {
    if (std::find(ids.begin(), ids.end(), r.id) == ids.end()) {
      continue;
    }
    auto* item = new QTreeWidgetItem({QString::number(r.id.value), QString::fromStdString(r.name),
                                      QString::fromStdString(r.port), QString::fromStdString(r.controller), "-"});
    for (const auto& w : r.widgets) {
      auto* child = new QTreeWidgetItem({QString::number(r.id.value), QString::fromStdString(w) + " widget"});
      item->addChild(child);
    }
    tree_->addTopLevelItem(item);
    item->setExpanded(false);
    if (r.id.value == selected) {
      tree_->setCurrentItem(item);
    }
  }
}

void MainWindow::selectRobot(int id) {
  for (const auto& r : experiment_.robots) {
    if (r.id.value == id) {
      panel_->setRobot(r);
      const int index = experiment_.vision.indexOf(r.id);
      if (index >= 0) {
        panel_->setColour(experiment_.vision.robots[static_cast<std::size_t>(index)].color);
      }
    }
  }
  for (int i = 0; i < tree_->topLevelItemCount(); ++i) {
    if (tree_->topLevelItem(i)->text(0).toInt() == id && tree_->currentItem() != tree_->topLevelItem(i)) {
      tree_->setCurrentItem(tree_->topLevelItem(i));
    }
  }
}

void MainWindow::startExperiment() {
  if (runtime_->state() != app::RuntimeState::ready) {
    return;
  }
  try {
    runtime_->start();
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
}

void MainWindow::emergencyStop() {
  runtime_->emergencyStop();
  statusBar()->showMessage("EMERGENCY STOP: every robot stopped (Pause / resume to continue)", 10000);
}

bool MainWindow::addNextRobot() {
  const auto ids = runtime_->robots();
  for (const auto& colour : experiment_.vision.robots) {
    if (std::find(ids.begin(), ids.end(), colour.id) != ids.end()) {
      continue;
    }
    app::ExperimentRobot robot = experiment_.robots.empty() ? app::ExperimentRobot{} : experiment_.robots.front();
    robot.id = colour.id;
    robot.name = colour.name;
    if (experiment_.source == app::SourceKind::simulated) {
      robot.port = "emulated";
      // A free spot: the arena point farthest from every robot on a coarse grid.
      std::vector<Vec2> taken;
      if (auto s = runtime_->latestSnapshot()) {
        for (const auto& o : s->robots) {
          if (o.visible) taken.push_back(o.pose.position());
        }
      }
      Vec2 best{0.3, 0.3};
      double best_d = -1.0;
      for (double x = 0.2; x < experiment_.vision.arena.width_m - 0.15; x += 0.1) {
        for (double y = 0.2; y < experiment_.vision.arena.height_m - 0.15; y += 0.1) {
          double d = 1e9;
          for (const Vec2& t : taken) d = std::min(d, distance(t, {x, y}));
          if (d > best_d) {
            best_d = d;
            best = {x, y};
          }
        }
      }
      robot.initial_pose = Pose2D{best.x, best.y, 0.0};
    } else {
      robot.port = "none";
    }
    try {
      runtime_->addRobot(robot);
    } catch (const std::exception& e) {
      QMessageBox::warning(this, "Cannot add robot", e.what());
      return false;
    }
    experiment_.robots.push_back(robot);
    refreshTree();
    return true;
  }
  statusBar()->showMessage("every configured marker colour is in use; add a colour to the vision config first", 5000);
  return false;
}

bool MainWindow::removeSelectedRobot() {
  if (tree_->currentItem() == nullptr) {
    return false;
  }
  const RobotId id{tree_->currentItem()->text(0).toInt()};
  const bool ok = runtime_->removeRobot(id);
  panel_->clearRobot();
  refreshTree();
  return ok;
}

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
    cv::Mat frame;
    {
      std::lock_guard<std::mutex> lock(frame_mutex_);
      frame = last_frame_.clone();
    }
    const int index = experiment_.vision.indexOf(panel_->robot());
    if (frame.empty() || index < 0) {
      statusBar()->showMessage("no frame yet, or the robot has no colour entry", 5000);
      return;
    }
    const vision::ColorModel m = vision::sampleColor(frame, {x_px, y_px}, 6.0);
    experiment_.vision.robots[static_cast<std::size_t>(index)].color = m;
    auto& doc_robots = experiment_.document["vision"]["robots"];
    for (auto& r : doc_robots) {
      if (r.value("id", -1) == panel_->robot().value) {
        r["color"] = {{"mean", {m.mean[0], m.mean[1], m.mean[2]}}, {"std", {m.std[0], m.std[1], m.std[2]}}};
      }
    }
    QString text = QString("robot %1 colour: mean RGB (%2, %3, %4), std (%5, %6, %7)")
                       .arg(panel_->robot().value)
                       .arg(m.mean[0], 0, 'f', 1)
                       .arg(m.mean[1], 0, 'f', 1)
                       .arg(m.mean[2], 0, 'f', 1)
                       .arg(m.std[0], 0, 'f', 1)
                       .arg(m.std[1], 0, 'f', 1)
                       .arg(m.std[2], 0, 'f', 1);
    for (const auto& c : vision::findColorConflicts(experiment_.vision)) {
      if (c.a == panel_->robot() || c.b == panel_->robot()) {
        text += "; WARNING: " + QString::fromStdString(c.message);
      }
    }
    panel_->setColour(m);
    applyVisionConfig(text);
    return;
  }
  if (click_mode_ == ClickMode::corners) {
    corner_clicks_.push_back({x_px, y_px});
    static const char* kNames[] = {"(0,0)", "(W,0)", "(W,H)", "(0,H)"};
    if (corner_clicks_.size() < 4) {
      statusBar()->showMessage(QString("click the arena corner %1").arg(kNames[corner_clicks_.size()]), 20000);
      return;
    }
    click_mode_ = ClickMode::none;
    nlohmann::json corners = nlohmann::json::array();
    for (std::size_t k = 0; k < 4; ++k) {
      experiment_.vision.image_corners_px[k] = corner_clicks_[k];
      corners.push_back({corner_clicks_[k].x, corner_clicks_[k].y});
    }
    experiment_.document["vision"]["arena"]["image_corners_px"] = corners;
    applyVisionConfig("arena corners set");
  }
}

bool MainWindow::exportPlotCsv(const QString& path) const {
  return plots_->exportCsv(path);
}

bool MainWindow::setOutputFolder(const QString& dir) {
  if (runtime_->state() != app::RuntimeState::ready) {
    statusBar()->showMessage("the output folder is chosen before Start", 5000);
    return false;
  }
  const std::string previous = runtime_->outputDir();
  std::unique_ptr<app::Runtime> next;
  app::Experiment current = currentSetup();
  try {
    next = std::make_unique<app::Runtime>(current, dir.toStdString());
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Cannot use this folder", e.what());
    return false;
  }
  runtime_ = std::move(next);  // the unstarted runtime goes; nothing ran in it
  experiment_ = current;
  if (out_dir_made_here_) {
    // The folder made for us at open holds only experiment.json: tidy it away.
    std::error_code ec;
    std::filesystem::remove(std::filesystem::path(previous) / "experiment.json", ec);
    std::filesystem::remove(previous, ec);
  }
  out_dir_made_here_ = false;
  attachRuntime();
  refreshTree();
  statusBar()->showMessage("records go to " + dir, 5000);
  return true;
}

void MainWindow::openCameraSettings() {
  using Mode = CameraDialog::Mode;
  const bool started = runtime_->state() != app::RuntimeState::ready;
  const Mode mode = experiment_.source != app::SourceKind::camera ? Mode::not_a_camera
                    : started                                     ? Mode::running_camera
                                                                  : Mode::before_start;
  auto* dialog = new CameraDialog(experiment_.camera, mode, this);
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
  if (experiment_.source != app::SourceKind::camera) {
    statusBar()->showMessage("the source is not a camera: nothing to set", 5000);
    return false;
  }
  const bool started = runtime_->state() != app::RuntimeState::ready;
  vision::CameraSettings next = settings;
  if (started) {  // only what can change between two frames
    const auto& was = experiment_.camera;
    next.device = was.device;
    next.width_px = was.width_px;
    next.height_px = was.height_px;
    next.fps = was.fps;
    next.fourcc = was.fourcc;
  }
  if (next.width_px != experiment_.vision.camera.width_px || next.height_px != experiment_.vision.camera.height_px) {
    QMessageBox::warning(this, "Resolution",
                         QString("The vision config is calibrated for %1 × %2 px; frames of another size are refused "
                                 "at Start. Recalibrate the arena corners for the new resolution.")
                             .arg(experiment_.vision.camera.width_px)
                             .arg(experiment_.vision.camera.height_px));
  }
  experiment_.camera = next;
  auto& src = experiment_.document["source"];
  src["device"] = next.device;
  src["width_px"] = next.width_px;
  src["height_px"] = next.height_px;
  src["fps"] = next.fps;
  src["fourcc"] = next.fourcc;
  auto optional = [&src](const char* key, const auto& value) {
    if (value) {
      src[key] = *value;
    } else {
      src.erase(key);
    }
  };
  optional("auto_exposure", next.auto_exposure);
  optional("exposure", next.exposure);
  optional("gain", next.gain);
  optional("auto_white_balance", next.auto_white_balance);
  optional("white_balance_k", next.white_balance_k);
  if (started) {
    return runtime_->applyCameraImageSettings(vision::imageSettingsOf(next));
  }
  return runtime_->setCameraSettings(next);  // Start opens the camera with them
}

bool MainWindow::setRobotWidgets(RobotId id, const std::vector<std::string>& widgets) {
  for (auto& r : experiment_.robots) {
    if (r.id == id) {
      r.widgets = widgets;
      if (panel_->robot() == id && panel_->widgets() != widgets) {
        panel_->setWidgets(widgets);
      }
      refreshTree();
      return true;
    }
  }
  return false;
}

void MainWindow::applyVisionConfig(const QString& what) {
  view_->setVisionConfig(experiment_.vision);
  try {
    if (runtime_->state() != app::RuntimeState::stopped) {
      runtime_->setVisionConfig(experiment_.vision);
    }
  } catch (const std::exception& e) {
    QMessageBox::warning(this, "Calibration not applied", e.what());
    return;
  }
  statusBar()->showMessage(what + " (the tracker uses it now; save the experiment to keep it)", 15000);
}

void MainWindow::onPlotTick() {
  std::deque<app::ControlReport> reports;
  {
    std::lock_guard<std::mutex> lock(reports_mutex_);
    reports.swap(reports_);
  }
  if (runtime_->state() == app::RuntimeState::ready) {
    return;
  }
  const double metres_per_step = EpuckGeometry{}.metresPerStep();
  if (!reports.empty()) {
    std::map<int, Vec2> targets;
    std::map<int, int> curves;
    for (const auto& c : reports.back().tick.commands) {
      std::optional<double> x;
      std::optional<double> y;
      for (const auto& d : c.diagnostics) {
        if (d.name == "target_x_m") x = d.value;
        if (d.name == "target_y_m") y = d.value;
        if (d.name == "curve_index" && std::isfinite(d.value)) curves[c.id.value] = static_cast<int>(d.value);
      }
      if (x && y) targets[c.id.value] = {*x, *y};
    }
    view_->setTargets(targets);
    view_->setCurveMembership(curves);
  }
  for (const auto& r : reports) {
    const double t = toSeconds(r.tick.stamp);
    if (r.tick.lambda2_true) {
      plots_->append("group", "λ2 true (weighted sensing graph)", t, *r.tick.lambda2_true);
    }
    for (const auto& c : r.tick.commands) {
      const QString robot = QString("robot %1").arg(c.id.value);
      plots_->append("commands", robot, t, 0.5 * (c.wheels.left_steps_s + c.wheels.right_steps_s) * metres_per_step);
      for (const auto& d : c.diagnostics) {
        const QString name = QString::fromStdString(d.name);
        if (name.startsWith("target_")) {
          continue;  // positions: drawn in the live view
        }
        if (name.contains("lambda", Qt::CaseInsensitive)) {
          plots_->append("group", robot + " " + name, t, d.value);
        } else if (name.endsWith("error_m") || name == "distance_to_goal_m") {
          plots_->append("error", robot + " " + name, t, d.value);
        } else {
          plots_->append("diagnostics", robot + " " + name, t, d.value);
        }
      }
    }
    for (const auto& [id, err] : r.position_error_m) {
      plots_->append("tracking", QString("robot %1").arg(id.value), t, err * 1000.0);
    }
  }
  if (!reports.empty()) {
    plots_->follow(toSeconds(reports.back().tick.stamp));
  }
}

void MainWindow::onPreviewTick() {
  if (!panel_->odometryShown() || runtime_->state() == app::RuntimeState::ready) {
    return;
  }
  std::optional<vision::MarkerPreview> preview;
  try {
    std::lock_guard<std::mutex> lock(frame_mutex_);
    preview = runtime_->markerPreview(last_frame_, panel_->robot(), 24);
  } catch (const std::exception& e) {
    statusBar()->showMessage(QString("odometry preview: %1").arg(e.what()), 5000);
  }
  panel_->updatePreview(preview);
}

void MainWindow::onSnapshot(const WorldSnapshot& s) {
  ++snapshots_;
  std::map<int, std::string> stopped;
  std::map<int, std::string> gates;
  {
    std::lock_guard<std::mutex> lock(gates_mutex_);
    gates = gates_;
  }
  for (const auto& [id, g] : gates) {
    if (g != "none") stopped[id] = g;
  }
  view_->setStopped(stopped);
  std::map<int, QRectF> rois;
  std::set<int> lost;  // of the run's robots (the vision config may list markers the run does not use)
  const std::vector<RobotId> in_run = runtime_->robots();
  if (const auto track = runtime_->latestTrack()) {
    for (const auto& r : track->robots) {
      if (!r.roi_px.empty()) {
        rois[r.id.value] = QRectF(r.roi_px.x, r.roi_px.y, r.roi_px.width, r.roi_px.height);
      }
      if (r.lost && std::find(in_run.begin(), in_run.end(), r.id) != in_run.end()) {
        lost.insert(r.id.value);
      }
      if (r.id == panel_->robot()) {
        panel_->updateTracking(r);
      }
    }
  }
  view_->setRois(rois);
  view_->setLost(lost);
  view_->setSnapshot(s);
  if (panel_->robot().value >= 0) {
    panel_->updatePose(s.find(panel_->robot()),
                       gates.count(panel_->robot().value) ? gates[panel_->robot().value] : "none");
  }
}

void MainWindow::onStatusTick() {
  const app::RuntimeMetrics m = runtime_->collectMetrics();
  const double t = runtime_->elapsedSeconds();
  // Camera rate over the last status period, from the frames captured.
  const std::uint64_t frames = m.frames_captured;
  if (t > fps_t_s_ + 1e-3) {
    fps_ = frames >= fps_frames_ ? static_cast<double>(frames - fps_frames_) / (t - fps_t_s_) : 0.0;
  }
  fps_frames_ = frames;
  fps_t_s_ = t;
  status_->setText(QString("%1 | t %2 s | %3 fps | frames %4 (dropped %5, view dropped %6) | capture→command p99 %7 "
                           "ms | safety stops %8")
                       .arg(app::toString(runtime_->state()))
                       .arg(t, 0, 'f', 1)
                       .arg(fps_, 0, 'f', 1)
                       .arg(frames)
                       .arg(m.dropped_frames)
                       .arg(frames_dropped_.load())
                       .arg(m.capture_to_written.p99, 0, 'f', 2)
                       .arg(m.safety_stops));
  if (const std::string failure = runtime_->failure(); !failure.empty()) {
    status_->setText(QString::fromStdString(failure) + " | " + status_->text());  // robots already stopped
  }
  std::map<int, std::string> gates;
  {
    std::lock_guard<std::mutex> lock(gates_mutex_);
    gates = gates_;
  }
  for (int i = 0; i < tree_->topLevelItemCount(); ++i) {
    auto* item = tree_->topLevelItem(i);
    const int rid = std::stoi(item->text(0).toStdString());
    const auto link = m.links.find(RobotId{rid});
    std::string state = link != m.links.end() ? link->second.state : "-";
    if (gates.count(rid) && gates[rid] != "none") state += " / " + gates[rid];
    item->setText(4, QString::fromStdString(state));
    if (panel_->robot().value == rid) {
      panel_->updateLink(link != m.links.end() ? app::toJson(link->second) : nlohmann::json());
    }
  }
  if (runtime_->state() != app::RuntimeState::ready) {
    if (auto s = runtime_->latestSnapshot()) {
      std::vector<Vec2> pts;
      for (const auto& o : s->robots) {
        if (o.visible) pts.push_back(o.pose.position());
      }
      if (!pts.empty()) {
        plots_->append("group", "spread (m)", t, spread(pts));
      }
    }
    for (const auto& [id, link] : m.links) {
      plots_->append("links", QString("robot %1").arg(id.value), t, link.rtt_mean_ms);
    }
  }
}

}  // namespace morepucks::gui
