// SPDX-License-Identifier: GPL-3.0-or-later
// The GUI under QT_QPA_PLATFORM=offscreen, on the simulated arena.
#include <QApplication>
#include <QElapsedTimer>
#include <QLineEdit>
#include <QPushButton>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <QtTest/QTest>

#include <gtest/gtest.h>

#include "morepucks/app/experiment.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/vision/calibration.hpp"

#include "camera_dialog.hpp"
#include "main_window.hpp"
#include "support/test_support.hpp"

namespace morepucks::gui {
namespace {

void spin(double seconds) {
  QElapsedTimer t;
  t.start();
  while (t.elapsed() < seconds * 1000) {
    QApplication::processEvents(QEventLoop::AllEvents, 20);
    QTest::qWait(10);
  }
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
      app_ = new QApplication(argc, argv);
    }
  }
  static QApplication* app_;
};
QApplication* Gui::app_ = nullptr;

TEST_F(Gui, LiveViewShowsMovingRobotsAndRobotsComeAndGoWhileRunning) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  EXPECT_EQ(w.robotTree()->topLevelItemCount(), 3);
  w.startExperiment();
  spin(1.5);
  EXPECT_GT(w.snapshotsShown(), 20U);
  EXPECT_GT(w.arenaView()->framesShown(), 10U);
  const auto before = w.runtime().latestSnapshot();
  ASSERT_TRUE(before);
  ASSERT_TRUE(w.addNextRobot());
  EXPECT_EQ(w.robotTree()->topLevelItemCount(), 4);
  spin(1.5);
  const auto after = w.runtime().latestSnapshot();
  ASSERT_TRUE(after);
  const auto* r1a = before->find(RobotId{1});
  const auto* r1b = after->find(RobotId{1});
  ASSERT_TRUE(r1a && r1b && r1a->visible && r1b->visible);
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
  spin(0.5);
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
  spin(0.3);
  EXPECT_EQ(w.robotTree()->topLevelItem(1)->text(3), "go_to_goal");
  w.stopExperiment();
  const std::string all = morepucks::test::readFile(dir.file("run/events.csv"));
  EXPECT_NE(all.find("controller_changed"), std::string::npos);
}

TEST_F(Gui, EmergencyStopHoldsEveryRobot) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  spin(1.0);
  QTest::keyClick(&w, Qt::Key_Space);
  spin(0.2);
  EXPECT_EQ(w.runtime().state(), app::RuntimeState::Paused);
  const double t_stop = w.runtime().elapsedSeconds();
  spin(0.6);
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
  // the stop had crossed the emulated Bluetooth latency.
  std::map<std::string, std::pair<double, double>> first_after;
  std::map<std::string, double> moved;
  std::ifstream truth(dir.file("run/truth.csv"));
  std::getline(truth, line);
  while (std::getline(truth, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() < 4 || std::stod(f[0]) < t_stop + 0.15) continue;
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

TEST_F(Gui, ClickingAMarkerSamplesItsColourAndFourClicksSetTheCorners) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  spin(1.0);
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
  EXPECT_TRUE(w.experiment().document["vision"]["robots"][1].contains("color"));
  EXPECT_EQ(w.runtime().visionConfig().robots[1].color.mean, sampled) << "the tracker uses the sample at once";
  spin(0.5);
  const auto after = w.runtime().latestSnapshot();
  ASSERT_TRUE(after);
  EXPECT_TRUE(after->find(RobotId{2})->visible) << "still tracked with the sampled colour";
  w.startCornerCalibration();
  for (const Vec2 corner : {Vec2{21, 464}, Vec2{619, 466}, Vec2{621, 14}, Vec2{19, 16}}) {
    w.onImageClicked(corner.x, corner.y);
  }
  EXPECT_EQ(w.experiment().vision.image_corners_px[1].x, 619);
  EXPECT_EQ(w.runtime().visionConfig().image_corners_px[1].x, 619) << "the tracker uses the clicked corners";
  EXPECT_EQ(w.experiment().document["vision"]["arena"]["image_corners_px"][3][1].get<double>(), 16.0);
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
  spin(1.0);
  ASSERT_TRUE(w.runtime().disconnectRobot(RobotId{2}));
  spin(0.8);
  EXPECT_NE(w.runtime().metrics()["links"]["2"].value("state", ""), "ready");
  ASSERT_TRUE(w.runtime().connectRobot(RobotId{2}));
  spin(1.5);
  EXPECT_EQ(w.runtime().metrics()["links"]["2"].value("state", ""), "ready");
  w.stopExperiment();
  const std::string all = morepucks::test::readFile(dir.file("run/events.csv"));
  EXPECT_NE(all.find("robot 2 stopped: link_down"), std::string::npos) << "the gate held it while disconnected";
}

TEST_F(Gui, VideoRecordingIsChosenBeforeStart) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  ASSERT_TRUE(w.runtime().setRecordVideo(true, true));
  w.startExperiment();
  EXPECT_FALSE(w.runtime().setRecordVideo(false, false)) << "too late once running";
  spin(1.0);
  w.stopExperiment();
  EXPECT_GT(std::filesystem::file_size(dir.file("run/video.avi")), 10000U);
}

TEST_F(Gui, PlotsShowConnectivityCommandsErrorsAndLinksAndExport) {
  morepucks::test::TempDir dir;
  auto e = app::loadExperiment(morepucks::test::sourcePath("config/experiments/sim-formation.json"));
  e.duration_s = 0;
  MainWindow w(e, dir.file("run"));
  w.show();
  w.startExperiment();
  spin(2.5);
  PlotPanel* p = w.plots();
  ASSERT_NE(p, nullptr);
  EXPECT_GT(p->chart("group")->history("λ2 of the sensing graph").size(), 10) << "lambda_2 at every control step";
  EXPECT_GT(p->chart("group")->history("spread (m)").size(), 1);
  EXPECT_GT(p->chart("commands")->history("robot 1").size(), 10);
  EXPECT_GT(p->chart("tracking")->history("robot 2").size(), 10);
  EXPECT_GT(p->chart("error")->history("robot 3 formation_error_m").size(), 10) << "the formation error per robot";
  EXPECT_GE(p->chart("links")->seriesNames().size(), static_cast<int>(e.robots.size()));
  EXPECT_EQ(w.arenaView()->targets().size(), e.robots.size()) << "each robot's place in the formation is drawn";
  EXPECT_GE(w.arenaView()->rois().size(), e.robots.size() - 1) << "the localisation ROIs are drawn";
  // The simulated camera renders at 30 fps (less on a machine loaded by a sanitizer build).
  EXPECT_GT(w.cameraFps(), 10.0) << w.statusText().toStdString();
  EXPECT_LT(w.cameraFps(), 36.0) << w.statusText().toStdString();
  EXPECT_TRUE(w.statusText().contains(" fps | frames ")) << w.statusText().toStdString();
  EXPECT_TRUE(p->chart("diagnostics")->seriesNames().filter("target_").isEmpty()) << "positions are not plotted";
  for (const QPointF& pt : p->chart("tracking")->history("robot 2")) {
    EXPECT_LT(pt.y(), 10.0) << "tracking error in mm";
  }
  // Pause: nothing is added; resume: it grows again.
  p->setPaused(true);
  const int before = p->chart("commands")->history("robot 1").size();
  spin(0.8);
  EXPECT_EQ(p->chart("commands")->history("robot 1").size(), before);
  p->setPaused(false);
  spin(0.8);
  EXPECT_GT(p->chart("commands")->history("robot 1").size(), before);
  w.stopExperiment();
  ASSERT_TRUE(w.exportPlotCsv(QString::fromStdString(dir.file("plots.csv"))));
  const std::string csv = morepucks::test::readFile(dir.file("plots.csv"));
  EXPECT_EQ(csv.rfind("plot,series,t_s,value\n", 0), 0U);
  EXPECT_NE(csv.find("group,\"λ2 of the sensing graph\","), std::string::npos);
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
  spin(1.5);
  EXPECT_GT(w.robotPanel()->previewMatchedPixels(), 40) << "pixels of robot 2's colour around its marker";
  EXPECT_FALSE(w.robotPanel()->previewImage().isNull());
  EXPECT_TRUE(w.robotPanel()->linkText().contains("battery 3650 (87%)")) << w.robotPanel()->linkText().toStdString();
  // Removing the odometry widget stops the preview; adding it back restarts it.
  ASSERT_TRUE(w.setRobotWidgets(RobotId{2}, {"communication", "control"}));
  EXPECT_FALSE(w.robotPanel()->odometryShown());
  ASSERT_TRUE(w.setRobotWidgets(RobotId{2}, {"communication", "odometry", "control"}));
  EXPECT_TRUE(w.robotPanel()->odometryShown());
  w.stopExperiment();
}

TEST_F(Gui, WidgetsAreAddedAndRemovedWhileRunningAndSaved) {
  morepucks::test::TempDir dir;
  MainWindow w(threeRobots(), dir.file("run"));
  w.show();
  w.startExperiment();
  spin(0.5);
  w.selectRobot(3);
  auto* toggle = w.robotPanel()->findChild<QPushButton*>("widget-toggle-communication");
  ASSERT_NE(toggle, nullptr);
  toggle->click();  // remove robot 3's communication widget, as the user would
  spin(0.2);
  QTreeWidgetItem* item = nullptr;
  for (int i = 0; i < w.robotTree()->topLevelItemCount(); ++i) {
    if (w.robotTree()->topLevelItem(i)->text(0) == "3") item = w.robotTree()->topLevelItem(i);
  }
  ASSERT_NE(item, nullptr);
  EXPECT_EQ(item->childCount(), 2) << "odometry and control remain";
  EXPECT_FALSE(w.setRobotWidgets(RobotId{42}, {}));
  ASSERT_TRUE(w.setRobotWidgets(RobotId{1}, {"odometry"}));
  spin(0.3);
  EXPECT_EQ(w.runtime().state(), app::RuntimeState::Running) << "widgets change while the experiment runs";
  w.stopExperiment();
  ASSERT_TRUE(w.saveExperimentTo(QString::fromStdString(dir.file("widgets.json"))));
  const auto back = app::loadExperiment(dir.file("widgets.json"));
  EXPECT_EQ(back.robots[0].widgets, std::vector<std::string>{"odometry"});
  EXPECT_EQ(back.robots[2].widgets, (std::vector<std::string>{"odometry", "control"}));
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
  spin(1.0);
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
  spin(0.5);
  CameraDialog dialog(sim.experiment().camera, CameraDialog::Mode::NotACamera);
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
  spin(1.0);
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

}  // namespace
}  // namespace morepucks::gui
