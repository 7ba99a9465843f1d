// SPDX-License-Identifier: GPL-3.0-or-later
// Building MainWindow's widgets: menus, the experiment toolbar, the robots, robot and plot docks and
// the status bar, each connected to the slot that does the work.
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
#include <QToolBar>
#include <QVBoxLayout>

#include "main_window.hpp"
#include "plugin_settings.hpp"
#include "studies_window.hpp"

namespace morepucks::gui {

void MainWindow::buildUi() {
  const app::Experiment& e = editor_.experiment();
  setWindowTitle(QString("MORE-pucks: %1").arg(QString::fromStdString(e.name)));
  view_ = new ArenaView(e.vision, e.channel.sensing_range_m, e.channel.communication_range_m);
  view_->setGeometry(e.geometry);
  setCentralWidget(view_);
  buildFileMenu();
  buildMenus();
  buildToolbar();
  QDockWidget* robots_dock = buildRobotsDock();
  QDockWidget* panel_dock = buildPanelDock();
  connectPanel();
  QDockWidget* plot_dock = buildPlotDock();
  buildStatusBar();
  refreshTree();
  resize(1400, 900);
  // First layout (before any saved one): the live view gets the space, the docks what they need.
  resizeDocks({plot_dock}, {280}, Qt::Vertical);
  resizeDocks({robots_dock, panel_dock}, {260, 520}, Qt::Horizontal);
  QSettings settings;
  restoreGeometry(settings.value("window/geometry").toByteArray());
  restoreState(settings.value("window/state").toByteArray());
  if (!e.source_file.empty()) {
    rememberRecent(QString::fromStdString(e.source_file));
  }
}

void MainWindow::chooseOutputFolder() {
  const QString dir = QFileDialog::getExistingDirectory(this, "Folder for this run's records", "runs");
  if (!dir.isEmpty()) {
    setOutputFolder(dir);
  }
}

void MainWindow::buildFileMenu() {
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
  file->addAction("Output &folder...", this, &MainWindow::chooseOutputFolder);
  file->addAction("&Plugin folders...", this, [this]() {
    const QStringList refusals = editPluginFolders(this);
    if (!refusals.isEmpty()) {
      QMessageBox::warning(this, "Plugin folders", refusals.join('\n'));
    }
  });
  file->addSeparator();
  file->addAction("&Studies...", this, []() {
    auto* w = new StudiesWindow;
    w->setAttribute(Qt::WA_DeleteOnClose);
    w->resize(1200, 850);
    w->show();
  });
  file->addAction("&Quit", this, &QWidget::close, QKeySequence::Quit);
}

void MainWindow::buildMenus() {
  auto* calib = menuBar()->addMenu("&Calibration");
  calib->addAction("Sample the selected robot's marker colour (click it)", this, &MainWindow::startColourSampling);
  calib->addAction("Arena corners (click (0,0), (W,0), (W,H), (0,H))", this, &MainWindow::startCornerCalibration);
  calib->addAction("Camera settings...", this, &MainWindow::openCameraSettings);
  calib->addAction("Wheels from the last run (odometry)...", this, &MainWindow::calibrateOdometryFromRun);
  auto* plots = menuBar()->addMenu("&Plots");
  auto* pause_plot = plots->addAction("Pause plots");
  pause_plot->setCheckable(true);
  connect(pause_plot, &QAction::toggled, this, [this](bool on) { plots_->setPaused(on); });
  plots->addAction("Export PNG of the plot shown...", this, [this]() {
    const QString path = QFileDialog::getSaveFileName(this, "Export plot", "plot.png", "PNG (*.png)");
    if (!path.isEmpty()) {
      plots_->exportPng(path);
    }
  });
  plots->addAction("Export CSV...", this, [this]() {
    const QString path = QFileDialog::getSaveFileName(this, "Export plot data", "plot.csv", "CSV (*.csv)");
    if (!path.isEmpty()) {
      exportPlotCsv(path);
    }
  });
}

void MainWindow::buildToolbar() {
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
  record_->setChecked(editor_.experiment().record.video);
  record_->setToolTip("video.avi with the tracked ids overlaid; choose before Start (CSV logs are always written)");
  connect(record_, &QCheckBox::toggled, this, [this](bool on) {
    if (!runtime_->setRecordVideo(on, true)) {
      const QSignalBlocker block(record_);
      record_->setChecked(!on);
      statusBar()->showMessage("video recording is chosen before Start", 4000);
      return;
    }
    editor_.setRecordVideo(on, true);
  });
  tools->addWidget(record_);
  folder_ = new QLabel;
  folder_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  tools->addWidget(folder_);
  auto* choose = new QPushButton("Folder...");
  choose->setToolTip("where this run's records go (before Start)");
  connect(choose, &QPushButton::clicked, this, &MainWindow::chooseOutputFolder);
  tools->addWidget(choose);
  for (const auto key : {Qt::Key_Space, Qt::Key_Escape}) {
    auto* sc = new QShortcut(QKeySequence(key), this);
    sc->setContext(Qt::ApplicationShortcut);
    connect(sc, &QShortcut::activated, this, &MainWindow::emergencyStop);
  }
}

QDockWidget* MainWindow::buildRobotsDock() {
  auto* dock = new QDockWidget("Virtual robots", this);
  dock->setObjectName("robots-dock");
  auto* widget = new QWidget;
  auto* layout = new QVBoxLayout(widget);
  tree_ = new QTreeWidget;
  tree_->setHeaderLabels({"id", "name", "port", "controller", "state"});
  tree_->header()->setSectionResizeMode(QHeaderView::ResizeToContents);
  layout->addWidget(tree_);
  auto* buttons = new QHBoxLayout;
  auto* add = new QPushButton("Add robot");
  auto* remove = new QPushButton("Remove robot");
  buttons->addWidget(add);
  buttons->addWidget(remove);
  layout->addLayout(buttons);
  dock->setWidget(widget);
  addDockWidget(Qt::LeftDockWidgetArea, dock);
  connect(add, &QPushButton::clicked, this, [this]() { addNextRobot(); });
  connect(remove, &QPushButton::clicked, this, [this]() { removeSelectedRobot(); });
  return dock;
}

QDockWidget* MainWindow::buildPanelDock() {
  auto* dock = new QDockWidget("Robot", this);
  dock->setObjectName("robot-dock");
  panel_ = new RobotPanel;
  auto* scroll = new QScrollArea;  // on a small screen the widgets scroll instead of overlapping
  scroll->setWidgetResizable(true);
  scroll->setWidget(panel_);
  dock->setWidget(scroll);
  addDockWidget(Qt::RightDockWidgetArea, dock);
  return dock;
}

void MainWindow::connectPanel() {
  connect(tree_, &QTreeWidget::currentItemChanged, this, [this](QTreeWidgetItem* item, QTreeWidgetItem*) {
    if (item != nullptr) {
      selectRobot(item->text(0).toInt());
    } else {
      panel_->clearRobot();
    }
  });
  connect(panel_, &RobotPanel::applyController, this,
          [this](RobotId id, const std::string& name, const control::ParamSet& params) {
            applyController(id, name, params);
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
          [this](RobotId id, const std::vector<app::WidgetKind>& widgets) { setRobotWidgets(id, widgets); });
}

QDockWidget* MainWindow::buildPlotDock() {
  plots_ = new PlotPanel;
  auto* dock = new QDockWidget("Plots", this);
  dock->setObjectName("plot-dock");
  dock->setWidget(plots_);
  addDockWidget(Qt::BottomDockWidgetArea, dock);
  return dock;
}

void MainWindow::buildStatusBar() {
  connect(view_, &ArenaView::clickedImage, this, &MainWindow::onImageClicked);
  status_ = new QLabel;
  mouse_ = new QLabel;
  statusBar()->addPermanentWidget(mouse_);
  statusBar()->addWidget(status_, 1);
  connect(view_, &ArenaView::mouseArena, this, [this](double x_m, double y_m) {
    mouse_->setText(QString("(%1, %2) m").arg(x_m, 0, 'f', 3).arg(y_m, 0, 'f', 3));
  });
}

}  // namespace morepucks::gui
