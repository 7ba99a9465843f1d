// SPDX-License-Identifier: GPL-3.0-or-later
// The main window's class: what it shows, the slots the menus and tests call, and its state. Its
// definitions are split by job: main_window.cpp (lifetime, the thread bridge, run controls),
// main_window_ui.cpp (building the widgets), main_window_setup.cpp (editing the experiment),
// main_window_calibration.cpp (clicks on the live view, camera settings) and main_window_ticks.cpp
// (the timers that refresh the view, plots and status).
#pragma once

#include <QCheckBox>
#include <QDockWidget>
#include <QLabel>
#include <QMainWindow>
#include <QTimer>
#include <QTreeWidget>
#include <atomic>
#include <deque>
#include <memory>
#include <mutex>

#include "morepucks/app/experiment_editor.hpp"
#include "morepucks/app/odometry_calibration.hpp"
#include "morepucks/app/runtime.hpp"

#include "arena_view.hpp"
#include "plot_panel.hpp"
#include "robot_panel.hpp"

namespace morepucks::gui {

/// The main window: the tree of virtual robots, the selected robot's communication / odometry /
/// control widgets, the live arena, a plot, experiment controls and a status bar. It drives an
/// app::Runtime and does no work of its own: runtime callbacks arrive on worker threads and are
/// marshalled here with queued invocations; frames the view cannot keep up with are dropped.
class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  /// Takes a loaded experiment; records go to `out_dir` (a fresh folder is made when empty).
  MainWindow(app::Experiment experiment, std::string out_dir, QWidget* parent = nullptr);
  ~MainWindow() override;

  app::Runtime& runtime() { return *runtime_; }
  QTreeWidget* robotTree() { return tree_; }
  RobotPanel* robotPanel() { return panel_; }
  ArenaView* arenaView() { return view_; }
  PlotPanel* plots() { return plots_; }
  std::uint64_t snapshotsShown() const { return snapshots_; }
  std::uint64_t framesDropped() const { return frames_dropped_.load(); }
  /// The status bar's text (state, time, fps, frames and drops, latency, safety stops).
  QString statusText() const { return status_->text(); }
  double cameraFps() const { return fps_; }

 public slots:
  void startExperiment();
  void togglePause();
  void stopExperiment();
  void emergencyStop();
  /// Adds the next robot whose colour is configured but unused (simulated: at a free spot).
  bool addNextRobot();
  bool removeSelectedRobot();
  void selectRobot(int id);
  /// Saves the whole setup (robots, ports, controllers, parameters, vision config and calibration)
  /// as an experiment file the CLI runs too. false (and a message) on failure.
  bool saveExperimentTo(const QString& path);
  void saveExperimentAs();
  /// Opens another experiment in a new window and closes this one.
  void openExperiment(const QString& path = QString());
  /// The next click on the live view samples the selected robot's marker colour.
  void startColourSampling();
  /// The next four clicks on the live view give the image corners of arena (0,0), (W,0), (W,H), (0,H).
  void startCornerCalibration();
  /// Handles a click on the live view (image pixels) in the current mode.
  void onImageClicked(double x_px, double y_px);
  /// The experiment as it would be saved and as Start records it (robots added and removed,
  /// controllers, widgets, sampled colours, calibrated corners, camera settings).
  const app::Experiment& experiment() const { return editor_.experiment(); }
  /// Writes every plotted series as CSV (plot,series,t_s,value). false on failure.
  bool exportPlotCsv(const QString& path) const;
  /// Before Start: the run's records go to `dir` instead (made if missing; must not hold a run).
  /// false (and a message) when already started or the folder cannot be used.
  bool setOutputFolder(const QString& dir);
  /// The camera settings dialog (device, resolution, fps, exposure, gain, white balance).
  void openCameraSettings();
  /// After a run: each robot's wheel diameter and axle from its camera track and step counters
  /// (measureWheelsOfLastRun), then offers them to the experiment (useWheelCalibration).
  void calibrateOdometryFromRun();
  /// app::calibrateRun on the stopped run's folder, written to its odometry-calibration.json;
  /// nullopt (with a message) before the run stopped or when its logs cannot be read.
  std::optional<std::map<RobotId, app::WheelCalibration>> measureWheelsOfLastRun();
  /// The experiment's robots take what `result` measured (both values); returns how many did.
  int useWheelCalibration(const std::map<RobotId, app::WheelCalibration>& result);
  /// Applies camera settings: before Start they are kept for it; while a camera runs, exposure /
  /// gain / white balance change now. false when nothing could be applied.
  bool applyCameraSettings(const vision::CameraSettings& settings);
  /// Adds or removes one of a robot's widgets.
  bool setRobotWidgets(RobotId id, const std::vector<app::WidgetKind>& widgets);

 private:
  void closeEvent(QCloseEvent* event) override;
  void buildUi();
  void buildFileMenu();
  void buildMenus();
  void buildToolbar();
  QDockWidget* buildRobotsDock();
  QDockWidget* buildPanelDock();
  void connectPanel();
  QDockWidget* buildPlotDock();
  void buildStatusBar();
  void chooseOutputFolder();
  void rememberRecent(const QString& path);
  void refreshTree();
  void onSnapshot(const WorldSnapshot& snapshot);
  void onStatusTick();
  void showStatus(const log::RunMetrics& run, double t);
  void updateLinkStates(const log::ArenaMetrics& m);
  void plotGroup(const log::ArenaMetrics& m, double t);
  void onPlotTick();
  void onPreviewTick();
  void attachRuntime();
  void applyController(RobotId id, const std::string& name, const control::ParamSet& params);
  void sampleColourAt(double x_px, double y_px);
  void addCornerClick(double x_px, double y_px);
  /// The tracker and the live view take the current vision config (after a calibration click).
  void applyVisionConfig(const QString& what);
  void samplingFor(RobotId id);
  std::map<int, std::string> gates() const;
  std::map<int, std::string> slips() const;  ///< robots whose wheels slip, with the discrepancy

  app::ExperimentEditor editor_;  // the one experiment: what is saved and what Start records
  std::unique_ptr<app::Runtime> runtime_;
  QTreeWidget* tree_ = nullptr;
  RobotPanel* panel_ = nullptr;
  ArenaView* view_ = nullptr;
  QLabel* status_ = nullptr;
  QLabel* mouse_ = nullptr;
  PlotPanel* plots_ = nullptr;
  QLabel* folder_ = nullptr;
  QCheckBox* record_ = nullptr;
  bool out_dir_made_here_ = false;  // removed again when another folder is chosen before Start
  double fps_ = 0.0;                // camera rate shown in the status bar (the runtime's capture_fps)
  QTimer status_timer_;
  QTimer plot_timer_;
  QTimer preview_timer_;
  std::mutex reports_mutex_;
  std::deque<app::ControlReport> reports_;  // control steps not plotted yet (bounded)
  std::atomic<bool> frame_pending_{false};
  std::atomic<std::uint64_t> frames_dropped_{0};
  std::uint64_t snapshots_ = 0;
  std::map<int, std::string> gates_;
  std::map<int, std::string> slips_;  // wheel_slip until wheel_slip_cleared (gates_mutex_)
  mutable std::mutex gates_mutex_;
  enum class ClickMode { none, sample_colour, corners } click_mode_ = ClickMode::none;
  std::vector<Vec2> corner_clicks_;
  mutable std::mutex frame_mutex_;
  cv::Mat last_frame_;
};

}  // namespace morepucks::gui
