// SPDX-License-Identifier: GPL-3.0-or-later
// The GUI under QT_QPA_PLATFORM=offscreen, on the simulated arena.
#include <QApplication>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QTimer>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <QtTest/QTest>

#include <gtest/gtest.h>

#include "morepucks/app/experiment.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/vision/calibration.hpp"

#include "arena_view.hpp"
#include "camera_dialog.hpp"
#include "exit_guard.hpp"
#include "main_window.hpp"
#include "plugin_settings.hpp"
#include "studies_window.hpp"
#include "support/test_support.hpp"

namespace morepucks::gui {
namespace {

/// Runs the Qt event loop until `pred` holds (true) or the deadline passes (false). The tests wait
/// for what they check, never for a fixed time: a loaded machine only makes the wait longer.
template <class Pred>
bool spinUntil(Pred pred, std::chrono::milliseconds deadline = morepucks::test::kDeadline) {
  return morepucks::test::waitFor(
      [&] {
        QApplication::processEvents(QEventLoop::AllEvents, 10);
        return pred();
      },
      deadline);
}

/// Waits until the window has shown `n` more snapshots (the live view keeps going).
bool spinSnapshots(MainWindow& w, std::uint64_t n) {
  const auto target = w.snapshotsShown() + n;
  return spinUntil([&] { return w.snapshotsShown() >= target; });
}

std::string linkState(MainWindow& w, int robot) {
  return w.runtime().metrics()["links"][std::to_string(robot)].value("state", "");
}

app::Experiment threeRobots() {
  auto e = app::loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.robots.resize(3);
  e.duration_s = 0;
  return e;
}

class Gui : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    static int argc = 1;
    static char name[] = "test_gui";
    static char* argv[] = {name, nullptr};
    if (QApplication::instance() == nullptr) {
      if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) {
        qputenv("QT_QPA_PLATFORM", "offscreen");  // no display needed (CI, ssh)
      }
      app_ = new GuardedApplication(argc, argv);  // the executable's application
    }
  }
  static QApplication* app_;
};
QApplication* Gui::app_ = nullptr;

TEST_F(Gui, AnExceptionOutOfAnEventHandlerEndsTheEventLoopWithCode1) {
  // Without GuardedApplication::notify, the throw would reach Qt's event loop and terminate the
  // process with the robots driving; with it, exec() returns 1 and main() destroys the window (and
  // its runtime, which stops every robot) as on any other way out (GuiExit.* runs that path).
  QTimer::singleShot(0, [] { throw std::runtime_error("a handler failed"); });
  EXPECT_EQ(QApplication::exec(), 1);
  QTimer::singleShot(0, [] { throw 42; });  // not even a std::exception
  EXPECT_EQ(QApplication::exec(), 1);
}

TEST_F(Gui, PluginFoldersArePersistedAndLoadedAndRefusalsReported) {
  const QString name = QCoreApplication::applicationName();
  QCoreApplication::setApplicationName("test_gui_plugin_folders");  // a settings file of its own
  const QString good = QString(MOREPUCKS_TEST_PLUGIN_DIR) + "/good";
  const QString clash = QString(MOREPUCKS_TEST_PLUGIN_DIR) + "/refused/clash_plugin.so";
  setPluginFolders({good, clash});
  EXPECT_EQ(pluginFolders(), (QStringList{good, clash}));
  const QStringList refusals = loadPluginPaths(pluginFolders());
  ASSERT_EQ(refusals.size(), 1) << refusals.join('\n').toStdString();
  EXPECT_TRUE(refusals[0].contains("clash_plugin.so: controller \"stop\" registered twice"))
      << refusals[0].toStdString();
  EXPECT_NE(control::ControllerRegistry::instance().find("plugin_drift"), nullptr);
  QSettings().clear();
  QCoreApplication::setApplicationName(name);
}

TEST_F(Gui, LiveViewShowsMovingRobotsAndRobotsComeAndGoWhileRunning) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  EXPECT_EQ(w.robotTree()->topLevelItemCount(), 3);
  w.startExperiment();
  ASSERT_TRUE(spinUntil([&] { return w.snapshotsShown() > 20U && w.arenaView()->framesShown() > 10U; }));
  EXPECT_GT(w.snapshotsShown(), 20U);
  EXPECT_GT(w.arenaView()->framesShown(), 10U);
  const auto before = w.runtime().latestSnapshot();
  ASSERT_TRUE(before);
  ASSERT_TRUE(w.addNextRobot());
  EXPECT_EQ(w.robotTree()->topLevelItemCount(), 4);
  const auto* r1a = before->find(RobotId{1});
  ASSERT_TRUE(r1a && r1a->visible);
  // Until robot 1 has moved 2 cm and the added robot is tracked.
  spinUntil([&] {
    const auto s = w.runtime().latestSnapshot();
    const auto* r1 = s ? s->find(RobotId{1}) : nullptr;
    const auto* r4 = s ? s->find(RobotId{4}) : nullptr;
    return r1 && r1->visible && distance(r1a->pose.position(), r1->pose.position()) > 0.02 && r4 && r4->visible;
  });
  const auto after = w.runtime().latestSnapshot();
  ASSERT_TRUE(after);
  const auto* r1b = after->find(RobotId{1});
  ASSERT_TRUE(r1b && r1b->visible);
  EXPECT_GT(distance(r1a->pose.position(), r1b->pose.position()), 0.02) << "robots move between two looks";
  const auto* added = after->find(RobotId{4});
  ASSERT_NE(added, nullptr);
  EXPECT_TRUE(added->visible) << "the added robot is rendered and tracked";
  w.selectRobot(1);
  ASSERT_TRUE(w.removeSelectedRobot());
  EXPECT_EQ(w.robotTree()->topLevelItemCount(), 3);
  const auto ids = w.runtime().robots();
  EXPECT_EQ(std::count(ids.begin(), ids.end(), RobotId{1}), 0);
  w.stopExperiment();
}

TEST_F(Gui, ParameterFormValidatesAndAppliesWhileRunning) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinSnapshots(w, 5));
  w.selectRobot(2);
  auto* panel = w.robotPanel();
  ASSERT_EQ(panel->robot(), RobotId{2});
  EXPECT_EQ(panel->controllerBox()->currentText(), "consensus_rendezvous");
  ASSERT_TRUE(panel->form()->setFieldText("gain_1_s", "abc"));
  EXPECT_FALSE(panel->applyButton()->isEnabled());
  EXPECT_TRUE(panel->form()->error().contains("gain_1_s"));
  ASSERT_TRUE(panel->form()->setFieldText("gain_1_s", "500"));
  EXPECT_FALSE(panel->applyButton()->isEnabled()) << "out of range";
  EXPECT_TRUE(panel->form()->error().contains("outside"));
  panel->controllerBox()->setCurrentText("go_to_goal");
  ASSERT_TRUE(panel->form()->setFieldText("goal_x_m", "1.5"));
  EXPECT_TRUE(panel->applyButton()->isEnabled());
  QTest::mouseClick(panel->applyButton(), Qt::LeftButton);
  EXPECT_TRUE(spinUntil([&] { return w.robotTree()->topLevelItem(1)->text(3) == "go_to_goal"; }));
  w.stopExperiment();
  const std::string all = morepucks::test::readFile(dir.file("run/events.csv"));
  EXPECT_NE(all.find("controller_changed"), std::string::npos);
}

TEST_F(Gui, EmergencyStopHoldsEveryRobot) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinSnapshots(w, 20));
  QTest::keyClick(&w, Qt::Key_Space);
  ASSERT_TRUE(spinUntil([&] { return w.runtime().state() == app::RuntimeState::paused; }));
  const double t_stop = w.runtime().elapsedSeconds();
  // Held for a while: 2 s of the run's clock and 30 more snapshots, however slow the machine.
  ASSERT_TRUE(spinUntil([&] { return w.runtime().elapsedSeconds() > t_stop + 2.0; }));
  ASSERT_TRUE(spinSnapshots(w, 30));
  w.stopExperiment();
  std::ifstream in(dir.file("run/commands.csv"));
  std::string line;
  std::getline(in, line);
  std::size_t after = 0;
  std::size_t held = 0;
  while (std::getline(in, line)) {
    if (std::stod(line.substr(0, line.find(','))) > t_stop + 0.05) {
      ++after;
      held += line.substr(line.rfind(',') + 1) == "halted" ? 1 : 0;
    }
  }
  EXPECT_GT(after, 0U);
  EXPECT_EQ(after, held) << "every command after the emergency stop is a stop";
  // It reached every link: the emulated e-pucks themselves stood still (simulator truth), once
  // the stop had crossed the emulated Bluetooth latency (milliseconds; 1.5 s is left for it, so
  // only a machine stalled for that long could fail this).
  std::map<std::string, std::pair<double, double>> first_after;
  std::map<std::string, double> moved;
  std::ifstream truth(dir.file("run/truth.csv"));
  std::getline(truth, line);
  while (std::getline(truth, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() < 4 || std::stod(f[0]) < t_stop + 1.5) continue;
    const double x = std::stod(f[2]);
    const double y = std::stod(f[3]);
    if (!first_after.count(f[1])) first_after[f[1]] = {x, y};
    moved[f[1]] = std::max(moved[f[1]], std::hypot(x - first_after[f[1]].first, y - first_after[f[1]].second));
  }
  EXPECT_EQ(moved.size(), 3U);
  for (const auto& [robot, m] : moved) {
    EXPECT_LT(m, 1e-4) << "robot " << robot << " kept moving after the emergency stop";
  }
  EXPECT_EQ(w.arenaView()->stopped().size(), 3U) << "the live view shows every robot held";
}

TEST_F(Gui, SaveThenLoadGivesTheSameSetup) {
  morepucks::test::TempDir dir;
  std::string saved;
  {
    MainWindow w(threeRobots(), dir.file("run"));
    w.selectRobot(3);
    w.robotPanel()->controllerBox()->setCurrentText("go_to_goal");
    ASSERT_TRUE(w.robotPanel()->form()->setFieldText("goal_y_m", "1.1"));
    QTest::mouseClick(w.robotPanel()->applyButton(), Qt::LeftButton);
    ASSERT_TRUE(w.saveExperimentTo(QString::fromStdString(dir.file("setup.json"))));
  }
  const auto back = app::loadExperiment(dir.file("setup.json"));
  ASSERT_EQ(back.robots.size(), 3U);
  EXPECT_EQ(back.robots[2].controller, "go_to_goal");
  EXPECT_DOUBLE_EQ(back.robots[2].params.real("goal_y_m"), 1.1);
  EXPECT_EQ(back.robots[0].controller, "consensus_rendezvous");
  MainWindow again(back, dir.file("run2"));
  EXPECT_EQ(again.robotTree()->topLevelItemCount(), 3);
  EXPECT_EQ(again.robotTree()->topLevelItem(2)->text(3), "go_to_goal");
}

TEST_F(Gui, EditsBeforeStartAreInTheRunsExperimentJson) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.selectRobot(3);
  w.robotPanel()->controllerBox()->setCurrentText("go_to_goal");
  ASSERT_TRUE(w.robotPanel()->form()->setFieldText("goal_y_m", "1.1"));
  QTest::mouseClick(w.robotPanel()->applyButton(), Qt::LeftButton);
  ASSERT_TRUE(w.setRobotWidgets(RobotId{2}, {app::WidgetKind::control}));
  ASSERT_TRUE(w.addNextRobot());
  w.selectRobot(1);
  ASSERT_TRUE(w.removeSelectedRobot());
  EXPECT_FALSE(std::filesystem::exists(dir.file("run/experiment.json"))) << "written at Start, not before";
  w.startExperiment();
  // The added robot is emulated and tracked (its link and emulator opened at Start).
  EXPECT_TRUE(spinUntil([&] {
    const auto s = w.runtime().latestSnapshot();
    const auto* added = s ? s->find(RobotId{4}) : nullptr;
    return added != nullptr && added->visible;
  }));
  w.stopExperiment();
  const auto recorded = app::loadExperiment(dir.file("run/experiment.json"));
  ASSERT_EQ(recorded.robots.size(), 3U);
  EXPECT_EQ(recorded.robots[0].id, RobotId{2});
  EXPECT_EQ(recorded.robots[0].widgets, std::vector<app::WidgetKind>{app::WidgetKind::control});
  EXPECT_EQ(recorded.robots[1].controller, "go_to_goal");
  EXPECT_DOUBLE_EQ(recorded.robots[1].params.real("goal_y_m"), 1.1);
  EXPECT_EQ(recorded.robots[2].id, RobotId{4}) << "the robot added before Start";
  EXPECT_EQ(recorded.robots[2].port, "emulated");
  EXPECT_EQ(app::experimentToJson(recorded), app::experimentToJson(w.experiment()));
}

TEST_F(Gui, ClickingAMarkerSamplesItsColourAndFourClicksSetTheCorners) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinUntil([&] {
    const auto snap = w.runtime().latestSnapshot();
    const auto* r = snap ? snap->find(RobotId{2}) : nullptr;
    return r != nullptr && r->visible;
  }));
  const auto s = w.runtime().latestSnapshot();
  ASSERT_TRUE(s);
  const auto* r2 = s->find(RobotId{2});
  ASSERT_TRUE(r2 != nullptr && r2->visible);
  const auto configured = w.experiment().vision.robots[1].color.mean;
  w.selectRobot(2);
  w.startColourSampling();
  const vision::Calibration cal(w.experiment().vision);
  // Sample beside the triangle, on the coloured square (barycentre + 2 cm to the robot's left).
  const Vec2 side = r2->pose.position() + Vec2{-std::sin(r2->pose.theta_rad), std::cos(r2->pose.theta_rad)} * 0.02;
  const Vec2 px = cal.toImage(side, 0.0);
  w.onImageClicked(px.x, px.y);
  const auto sampled = w.experiment().vision.robots[1].color.mean;
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(sampled[c], configured[c], 25.0) << "channel " << c;
  }
  EXPECT_EQ(app::experimentToJson(w.experiment())["vision"]["robots"][1]["color"]["mean"][0].get<double>(), sampled[0])
      << "the sample is in the experiment as it is saved";
  EXPECT_EQ(w.runtime().visionConfig().robots[1].color.mean, sampled) << "the tracker uses the sample at once";
  ASSERT_TRUE(spinSnapshots(w, 10));
  const auto after = w.runtime().latestSnapshot();
  ASSERT_TRUE(after);
  EXPECT_TRUE(after->find(RobotId{2})->visible) << "still tracked with the sampled colour";
  w.startCornerCalibration();
  for (const Vec2 corner : {Vec2{21, 464}, Vec2{619, 466}, Vec2{621, 14}, Vec2{19, 16}}) {
    w.onImageClicked(corner.x, corner.y);
  }
  EXPECT_EQ(w.experiment().vision.image_corners_px[1].x, 619);
  EXPECT_EQ(w.runtime().visionConfig().image_corners_px[1].x, 619) << "the tracker uses the clicked corners";
  EXPECT_EQ(app::experimentToJson(w.experiment())["vision"]["arena"]["image_corners_px"][3][1].get<double>(), 16.0);
  w.stopExperiment();
  ASSERT_TRUE(w.saveExperimentTo(QString::fromStdString(dir.file("calibrated.json"))));
  const auto back = app::loadExperiment(dir.file("calibrated.json"));
  EXPECT_EQ(back.vision.image_corners_px[2].y, 14);
  EXPECT_TRUE(w.exportPlotCsv(QString::fromStdString(dir.file("plot.csv"))));
}

TEST_F(Gui, DisconnectStopsTheRobotAndConnectBringsItBack) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinUntil([&] { return linkState(w, 2) == "ready"; }));
  ASSERT_TRUE(w.runtime().disconnectRobot(RobotId{2}));
  // Disconnected, and the gate has held the robot (its event is on disk: events are flushed).
  const std::string events = dir.file("run/events.csv");
  EXPECT_TRUE(spinUntil([&] {
    return linkState(w, 2) != "ready" &&
           morepucks::test::readFile(events).find("robot 2 held at zero: link_down") != std::string::npos;
  })) << linkState(w, 2);
  ASSERT_TRUE(w.runtime().connectRobot(RobotId{2}));
  EXPECT_TRUE(spinUntil([&] { return linkState(w, 2) == "ready"; })) << linkState(w, 2);
  w.stopExperiment();
  const std::string all = morepucks::test::readFile(dir.file("run/events.csv"));
  EXPECT_NE(all.find("robot 2 held at zero: link_down"), std::string::npos) << "the gate held it while disconnected";
}

TEST_F(Gui, VideoRecordingIsChosenBeforeStart) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  ASSERT_TRUE(w.runtime().setRecordVideo(true, true));
  w.startExperiment();
  EXPECT_FALSE(w.runtime().setRecordVideo(false, false)) << "too late once running";
  ASSERT_TRUE(spinSnapshots(w, 30));
  w.stopExperiment();
  EXPECT_GT(std::filesystem::file_size(dir.file("run/video.avi")), 10000U);
}

TEST_F(Gui, TheLiveViewShowsWhoTracksWhichCurve) {
  // The curve experiment: the robots ask to join the ellipse by message passing; the view rings
  // each robot in its curve's colour from the controller's curve_index, and plots its error.
  morepucks::test::TempDir dir;
  auto e = app::loadExperiment(morepucks::test::sourcePath("config/experiments/thesis-curve.json"));
  e.duration_s = 0;
  MainWindow w(e, dir.file("run"));
  w.show();
  w.startExperiment();
  const auto onCurve = [&] {
    const auto& m = w.arenaView()->curveMembership();
    return m.size() == e.robots.size() && std::any_of(m.begin(), m.end(), [](const auto& r) { return r.second == 0; });
  };
  ASSERT_TRUE(spinUntil(onCurve)) << "no robot was ever shown on the curve";
  for (const auto& [id, curve] : w.arenaView()->curveMembership()) {
    EXPECT_GE(curve, -1) << "robot " << id;
    EXPECT_LE(curve, 0) << "robot " << id << ": the experiment has one curve";
  }
  EXPECT_TRUE(spinUntil([&] { return !w.plots()->chart("error")->history("robot 1 curve_error_m").empty(); }));
  EXPECT_EQ(ArenaView::curveColour(0), ArenaView::curveColour(8)) << "the palette repeats after eight";
  EXPECT_NE(ArenaView::curveColour(0), ArenaView::curveColour(1));
  w.stopExperiment();
}

TEST_F(Gui, ARobotTheTrackerLosesIsShownLostWithWhatToDo) {
  morepucks::test::TempDir dir;
  auto e = threeRobots();
  e.vision.tracking.lost_event_s = 0.3;
  MainWindow w(e, dir.file("run"));
  w.show();
  w.startExperiment();
  w.selectRobot(2);
  ASSERT_TRUE(spinSnapshots(w, 10));
  EXPECT_TRUE(w.arenaView()->lost().empty());
  ASSERT_TRUE(spinUntil([&] { return w.robotPanel()->trackingText().contains("lighting gain"); }));
  EXPECT_FALSE(w.robotPanel()->trackingText().contains("LOST"));
  // The tracker now looks for robot 2 in a colour no marker has (cyan): it is lost 0.3 s later.
  auto config = w.runtime().visionConfig();
  config.robots[1].color.mean = {40.0, 220.0, 220.0};
  w.runtime().setVisionConfig(config);
  ASSERT_TRUE(spinUntil([&] { return w.arenaView()->lost() == std::set<int>{2}; })) << "robot 2 never shown lost";
  ASSERT_TRUE(spinUntil([&] { return w.robotPanel()->trackingText().contains("LOST"); }));
  EXPECT_TRUE(w.robotPanel()->trackingText().contains("recalibrate")) << w.robotPanel()->trackingText().toStdString();
  w.stopExperiment();
  // events.csv has robot 2's robot_lost, and none for the markers of the vision config the run does
  // not use (robots 4-8).
  std::ifstream events(dir.file("run/events.csv"));
  std::string line;
  std::set<std::string> lost_robots;
  while (std::getline(events, line)) {
    if (line.find(",robot_lost,") != std::string::npos) {
      lost_robots.insert(line.substr(line.find(',') + 1, line.find(",robot_lost,") - line.find(',') - 1));
    }
  }
  EXPECT_EQ(lost_robots, std::set<std::string>{"2"});
}

TEST_F(Gui, AHiddenRobotIsDrawnPredictedAndTheRunCalibratesTheWheels) {
  morepucks::test::TempDir dir;
  auto e = threeRobots();
  ASSERT_EQ(e.pose_source, app::PoseSourceMode::fused);
  // A hand over robot 2 from 1.5 s for 30 s: the view then shows it where its counters say.
  const Pose2D start = *e.robots[1].initial_pose;
  e.simulation.occlusions.push_back({1.5, 30.0, start.position(), {0.15, 0.15}});
  MainWindow w(e, dir.file("run"));
  w.show();
  w.startExperiment();
  w.selectRobot(2);
  auto predicted = [&] {
    const RobotObservation* o = w.arenaView()->snapshot().find(RobotId{2});
    return o != nullptr && o->source == PoseSource::predicted && o->pos_std_m > 0.0;
  };
  ASSERT_TRUE(spinUntil(predicted)) << "robot 2 never drawn predicted";
  ASSERT_TRUE(spinUntil([&] { return w.robotPanel()->poseText().contains("PREDICTED"); }))
      << w.robotPanel()->poseText().toStdString();
  const RobotObservation* seen = w.arenaView()->snapshot().find(RobotId{1});
  ASSERT_NE(seen, nullptr);
  EXPECT_EQ(seen->source, PoseSource::fused) << "robot 1 is seen and fused";
  EXPECT_EQ(w.runtime().safetyStops(), 0U) << "a predicted robot is not stopped";
  EXPECT_FALSE(w.measureWheelsOfLastRun()) << "only after the run";
  w.stopExperiment();
  const auto result = w.measureWheelsOfLastRun();
  ASSERT_TRUE(result);
  EXPECT_TRUE(std::filesystem::exists(dir.file("run/odometry-calibration.json")));
  EXPECT_EQ(result->size(), 3U) << "every robot reported its counters";
  // Whatever the short run measured, the experiment takes only what it could measure.
  app::WheelCalibration known;
  known.wheel_diameter_m = 0.0415;
  known.axle_length_m = 0.0525;
  EXPECT_EQ(w.useWheelCalibration({{RobotId{3}, known}}), 1);
  EXPECT_EQ(w.experiment().robots[2].model.epuck.wheel_diameter_m, 0.0415);
  EXPECT_EQ(w.experiment().robots[2].model.epuck.axle_m, 0.0525);
}

TEST_F(Gui, ARobotPushingAWallIsShownSlipping) {
  morepucks::test::TempDir dir;
  auto e = threeRobots();
  e.safety_filter.enabled = false;
  e.robots.resize(1);
  // Robot 1 drives straight into the wall below it (0.06 m/s) and goes on turning its wheels there.
  e.robots[0].initial_pose = Pose2D{0.5, 0.12, -1.5707963};
  e.robots[0].controller = "constant_wheel_speeds";
  const control::ControllerInfo* wheels = control::ControllerRegistry::instance().find("constant_wheel_speeds");
  ASSERT_NE(wheels, nullptr);
  e.robots[0].params = control::ParamSet::resolve(
      wheels->params, {{"left_steps_s", control::ParamValue(450.0)}, {"right_steps_s", control::ParamValue(450.0)}},
      "constant_wheel_speeds");
  MainWindow w(e, dir.file("run"));
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinUntil([&] { return w.arenaView()->slipping().count(1) != 0; })) << "robot 1 never shown slipping";
  EXPECT_NE(w.arenaView()->slipping().at(1).find("cm"), std::string::npos) << "the discrepancy is shown";
  w.stopExperiment();
}

TEST_F(Gui, PlotsShowConnectivityCommandsErrorsAndLinksAndExport) {
  morepucks::test::TempDir dir;
  auto e = app::loadExperiment(morepucks::test::sourcePath("config/experiments/sim-formation.json"));
  e.duration_s = 0;
  MainWindow w(e, dir.file("run"));
  w.show();
  w.startExperiment();
  PlotPanel* p = w.plots();
  ASSERT_NE(p, nullptr);
  ASSERT_TRUE(spinUntil([&] {
    return p->chart("group")->history("λ2 true (weighted sensing graph)").size() > 10 &&
           p->chart("group")->history("spread (m)").size() > 1 &&
           p->chart("commands")->history("robot 1").size() > 10 &&
           p->chart("tracking")->history("robot 2").size() > 10 &&
           p->chart("error")->history("robot 3 formation_error_m").size() > 10 &&
           p->chart("links")->seriesNames().size() >= static_cast<int>(e.robots.size()) &&
           w.arenaView()->rois().size() + 1 >= e.robots.size() && w.cameraFps() > 0.0;
  }));
  EXPECT_GT(p->chart("group")->history("λ2 true (weighted sensing graph)").size(), 10)
      << "lambda_2 at every control step";
  EXPECT_GT(p->chart("group")->history("spread (m)").size(), 1);
  EXPECT_GT(p->chart("commands")->history("robot 1").size(), 10);
  EXPECT_GT(p->chart("tracking")->history("robot 2").size(), 10);
  EXPECT_GT(p->chart("error")->history("robot 3 formation_error_m").size(), 10) << "the formation error per robot";
  EXPECT_GE(p->chart("links")->seriesNames().size(), static_cast<int>(e.robots.size()));
  EXPECT_EQ(w.arenaView()->targets().size(), e.robots.size()) << "each robot's place in the formation is drawn";
  EXPECT_GE(w.arenaView()->rois().size(), e.robots.size() - 1) << "the localisation ROIs are drawn";
  // The frame rate is shown (its value depends on the machine's load; the simulated camera's rate
  // is measured in docs/benchmarks.md, not asserted here).
  EXPECT_GT(w.cameraFps(), 0.0) << w.statusText().toStdString();
  EXPECT_TRUE(w.statusText().contains(" fps | frames ")) << w.statusText().toStdString();
  EXPECT_TRUE(w.statusText().contains("safety filter on (D_s 0.10 m)")) << "the experiment's filter, on by default";
  EXPECT_TRUE(p->chart("diagnostics")->seriesNames().filter("target_").isEmpty()) << "positions are not plotted";
  for (const QPointF& pt : p->chart("tracking")->history("robot 2")) {
    EXPECT_LT(pt.y(), 10.0) << "tracking error in mm";
  }
  // Pause: nothing is added; resume: it grows again.
  p->setPaused(true);
  const int before = p->chart("commands")->history("robot 1").size();
  ASSERT_TRUE(spinSnapshots(w, 20));  // control steps went on meanwhile
  EXPECT_EQ(p->chart("commands")->history("robot 1").size(), before);
  p->setPaused(false);
  EXPECT_TRUE(spinUntil([&] { return p->chart("commands")->history("robot 1").size() > before; }));
  w.stopExperiment();
  ASSERT_TRUE(w.exportPlotCsv(QString::fromStdString(dir.file("plots.csv"))));
  const std::string csv = morepucks::test::readFile(dir.file("plots.csv"));
  EXPECT_EQ(csv.rfind("plot,series,t_s,value\n", 0), 0U);
  EXPECT_NE(csv.find("group,\"λ2 true (weighted sensing graph)\","), std::string::npos);
  EXPECT_NE(csv.find("error,\"robot 3 formation_error_m\","), std::string::npos);
  p->setCurrentIndex(0);
  ASSERT_TRUE(p->exportPng(QString::fromStdString(dir.file("plot.png"))));
  EXPECT_GT(std::filesystem::file_size(dir.file("plot.png")), 1000U);
}

TEST_F(Gui, OdometryWidgetShowsTheMatchMaskAndTriangle) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  w.selectRobot(2);
  spinUntil([&] {
    return w.robotPanel()->previewMatchedPixels() > 40 && !w.robotPanel()->previewImage().isNull() &&
           w.robotPanel()->linkText().contains("battery 3650 (87%)");
  });
  EXPECT_GT(w.robotPanel()->previewMatchedPixels(), 40) << "pixels of robot 2's colour around its marker";
  EXPECT_FALSE(w.robotPanel()->previewImage().isNull());
  EXPECT_TRUE(w.robotPanel()->linkText().contains("battery 3650 (87%)")) << w.robotPanel()->linkText().toStdString();
  // Removing the odometry widget stops the preview; adding it back restarts it.
  ASSERT_TRUE(w.setRobotWidgets(RobotId{2}, {app::WidgetKind::communication, app::WidgetKind::control}));
  EXPECT_FALSE(w.robotPanel()->odometryShown());
  ASSERT_TRUE(w.setRobotWidgets(RobotId{2}, {app::kWidgetKinds.begin(), app::kWidgetKinds.end()}));
  EXPECT_TRUE(w.robotPanel()->odometryShown());
  w.stopExperiment();
}

TEST_F(Gui, WidgetsAreAddedAndRemovedWhileRunningAndSaved) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinSnapshots(w, 5));
  w.selectRobot(3);
  auto* toggle = w.robotPanel()->findChild<QPushButton*>("widget-toggle-communication");
  ASSERT_NE(toggle, nullptr);
  toggle->click();  // remove robot 3's communication widget, as the user would
  QTreeWidgetItem* item = nullptr;
  for (int i = 0; i < w.robotTree()->topLevelItemCount(); ++i) {
    if (w.robotTree()->topLevelItem(i)->text(0) == "3") item = w.robotTree()->topLevelItem(i);
  }
  ASSERT_NE(item, nullptr);
  spinUntil([&] { return item->childCount() == 2; });
  EXPECT_EQ(item->childCount(), 2) << "odometry and control remain";
  EXPECT_FALSE(w.setRobotWidgets(RobotId{42}, {}));
  ASSERT_TRUE(w.setRobotWidgets(RobotId{1}, {app::WidgetKind::odometry}));
  ASSERT_TRUE(spinSnapshots(w, 5));
  EXPECT_EQ(w.runtime().state(), app::RuntimeState::running) << "widgets change while the experiment runs";
  w.stopExperiment();
  ASSERT_TRUE(w.saveExperimentTo(QString::fromStdString(dir.file("widgets.json"))));
  const auto back = app::loadExperiment(dir.file("widgets.json"));
  EXPECT_EQ(back.robots[0].widgets, std::vector<app::WidgetKind>{app::WidgetKind::odometry});
  EXPECT_EQ(back.robots[2].widgets,
            (std::vector<app::WidgetKind>{app::WidgetKind::odometry, app::WidgetKind::control}));
  EXPECT_EQ(back.robots[1].widgets.size(), 3U);
}

TEST_F(Gui, OutputFolderIsChosenBeforeStart) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("first"));
  ASSERT_TRUE(w.addNextRobot());  // a fourth robot, kept when the runtime is rebuilt
  ASSERT_TRUE(w.setOutputFolder(QString::fromStdString(dir.file("chosen"))));
  EXPECT_EQ(w.runtime().outputDir(), dir.file("chosen"));
  EXPECT_EQ(w.runtime().robots().size(), 4U);
  w.startExperiment();
  EXPECT_FALSE(w.setOutputFolder(QString::fromStdString(dir.file("late")))) << "too late once running";
  ASSERT_TRUE(spinSnapshots(w, 20));
  w.stopExperiment();
  EXPECT_GT(std::filesystem::file_size(dir.file("chosen/poses.csv")), 100U);
  EXPECT_FALSE(std::filesystem::exists(dir.file("late")));
}

TEST_F(Gui, CameraSettingsAreKeptForStartAndSaved) {
  morepucks::test::TempDir dir;
  auto cam = app::loadExperiment(morepucks::test::sourcePath("config/experiments/real-arena-template.json"));
  MainWindow w(cam, dir.file("cam"));
  vision::CameraSettings s = w.experiment().camera;
  s.auto_white_balance = false;
  s.white_balance_k = 4300;
  s.exposure = 120;
  s.auto_exposure = false;
  EXPECT_TRUE(w.applyCameraSettings(s));
  EXPECT_EQ(w.experiment().camera.white_balance_k, 4300);
  ASSERT_TRUE(w.saveExperimentTo(QString::fromStdString(dir.file("camera.json"))));
  const auto back = app::loadExperiment(dir.file("camera.json"));
  EXPECT_EQ(back.camera.white_balance_k, 4300);
  EXPECT_EQ(back.camera.auto_white_balance, false);
  EXPECT_EQ(back.camera.exposure, 120);
  // The simulated arena has no camera settings to apply, and its dialog says what it renders.
  MainWindow sim(threeRobots(), dir.file("sim"));
  EXPECT_FALSE(sim.applyCameraSettings(s));
  sim.startExperiment();
  ASSERT_TRUE(spinUntil([&] { return sim.runtime().cameraReport().has_value(); }));
  CameraDialog dialog(sim.experiment().camera, CameraDialog::Mode::not_a_camera);
  dialog.showReport(sim.runtime().cameraReport());
  EXPECT_TRUE(dialog.reportText().contains("simulated camera")) << dialog.reportText().toStdString();
  EXPECT_TRUE(dialog.reportText().contains("640 × 480")) << dialog.reportText().toStdString();
  sim.stopExperiment();
}

TEST_F(Gui, LiveViewDrawsTheArenaObstacles) {
  morepucks::test::TempDir dir;
  auto e = threeRobots();
  CircleObstacle post{{1.6, 1.1}, 0.08};
  e.vision.arena.obstacles.emplace_back(post);
  MainWindow w(e, dir.file("run"));
  w.resize(1400, 1000);
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinUntil([&] { return w.arenaView()->framesShown() > 5U; }));
  ArenaView* view = w.arenaView();
  const QImage shot = view->grab().toImage();
  const vision::Calibration cal(e.vision);
  const QPointF inside = view->imageToWidget(cal.toImage(post.center_m, 0.0));
  const QPointF outside = view->imageToWidget(cal.toImage(Vec2{1.6, 0.3}, 0.0));
  const QColor in = shot.pixelColor(inside.toPoint());
  const QColor out = shot.pixelColor(outside.toPoint());
  EXPECT_GT(in.red() - in.green(), 40) << "the obstacle is tinted red";
  EXPECT_LT(std::abs(out.red() - out.green()), 25) << "the floor elsewhere is not";
  w.stopExperiment();
}

TEST_F(Gui, LiveViewDrawsTheSharedGeometry) {
  morepucks::test::TempDir dir;
  auto e = threeRobots();
  e.geometry.add("ring", ClosedCurve::circle({1.0, 0.75}, 0.5));
  MainWindow w(e, dir.file("run"));
  w.resize(1400, 1000);
  w.show();
  w.startExperiment();
  ASSERT_TRUE(spinUntil([&] { return w.arenaView()->framesShown() > 5U; }));
  ArenaView* view = w.arenaView();
  const QImage shot = view->grab().toImage();
  const vision::Calibration cal(e.vision);
  // On the circle (closed form), at four angles away from the robots: green; well inside it: not.
  int green = 0;
  for (double a : {0.3, 1.9, 3.5, 5.1}) {
    const Vec2 on{1.0 + 0.5 * std::cos(a), 0.75 + 0.5 * std::sin(a)};
    const QColor c = shot.pixelColor(view->imageToWidget(cal.toImage(on, 0.0)).toPoint());
    green += c.green() - std::max(c.red(), c.blue()) > 60 ? 1 : 0;
  }
  EXPECT_GE(green, 3) << "the curve is drawn where its closed form says";
  const QColor off = shot.pixelColor(view->imageToWidget(cal.toImage(Vec2{1.0, 1.0}, 0.0)).toPoint());
  EXPECT_LT(off.green() - std::max(off.red(), off.blue()), 40) << "and only there";
  w.stopExperiment();
}

TEST_F(Gui, StudiesWindowRunsAStudyAndShowsItsSummaryAndPlots) {
  morepucks::test::TempDir dir;
  StudiesWindow w;
  w.show();
  EXPECT_FALSE(w.run()) << "no scenario yet";
  EXPECT_TRUE(w.status().contains("Cannot run")) << w.status().toStdString();
  w.setScenario(QString::fromStdString(morepucks::test::sourcePath("config/scenarios/formation.json")));
  w.setSeeds("3");
  w.setGrid("/duration_s=[5, 10]");
  w.setOutput(QString::fromStdString(dir.file("study")));
  ASSERT_TRUE(w.run());
  ASSERT_TRUE(spinUntil([&] { return !w.running() && w.status().startsWith("Study in"); })) << w.status().toStdString();
  EXPECT_TRUE(w.summaryText().contains("diagnostics.formation_error_m.final")) << w.summaryText().toStdString();
  EXPECT_TRUE(w.summaryText().contains("3 runs, 0 failed"));
  EXPECT_GT(w.plotCount(), 10);
  StudiesWindow other;
  EXPECT_TRUE(other.openStudy(QString::fromStdString(dir.file("study")))) << "an existing study folder opens";
  EXPECT_EQ(other.plotCount(), w.plotCount());
  EXPECT_FALSE(other.openStudy(QString::fromStdString(dir.file("nothing"))));
  w.setGrid("duration_s=[5]");
  EXPECT_FALSE(w.run());
  EXPECT_TRUE(w.status().contains("is not a JSON pointer")) << w.status().toStdString();
}

}  // namespace
}  // namespace morepucks::gui
