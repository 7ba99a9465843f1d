// SPDX-License-Identifier: GPL-3.0-or-later
// ExperimentEditor: each edit changes the typed experiment as a file edited by hand would, and
// refuses what the experiment file's reader refuses; freeSpot() against a brute-force oracle.
#include <gtest/gtest.h>

#include "morepucks/app/experiment_editor.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

#include "app_test_util.hpp"

namespace morepucks::app {
namespace {

Experiment twoRobots() {
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.robots.resize(2);
  return e;
}

TEST(FreeSpot, IsTheGridPointFarthestFromEveryRobot) {
  const Arena arena;  // 2.0 m x 1.5 m
  EXPECT_EQ(freeSpot(arena, {}), (Vec2{0.2, 0.2})) << "nothing taken: the grid's first point";
  // One robot in the lower-left corner: the farthest grid point is the upper-right one.
  const Vec2 far = freeSpot(arena, {{0.2, 0.2}});
  EXPECT_NEAR(far.x, 1.8, 1e-9);
  EXPECT_NEAR(far.y, 1.3, 1e-9);
  // Brute force over the same grid, written from the definition.
  const std::vector<Vec2> taken{{0.4, 0.3}, {1.7, 1.2}, {1.0, 0.7}};
  double best = -1.0;
  for (int i = 0; 0.2 + 0.1 * i < arena.width_m - 0.15 - 1e-9; ++i) {
    for (int j = 0; 0.2 + 0.1 * j < arena.height_m - 0.15 - 1e-9; ++j) {
      double d = 1e9;
      for (const Vec2& t : taken) d = std::min(d, distance(t, {0.2 + 0.1 * i, 0.2 + 0.1 * j}));
      best = std::max(best, d);
    }
  }
  const Vec2 spot = freeSpot(arena, taken);
  double d = 1e9;
  for (const Vec2& t : taken) d = std::min(d, distance(t, spot));
  EXPECT_NEAR(d, best, 1e-9);
  EXPECT_TRUE(arena.inside(spot, 0.15));
  Arena tiny;
  tiny.width_m = 0.3;
  tiny.height_m = 0.3;
  EXPECT_EQ(freeSpot(tiny, {}), (Vec2{0.3, 0.3})) << "no grid point fits";
}

TEST(ExperimentEditor, AddsTheNextColourAtAFreeSpotAndRemovesRobots) {
  ExperimentEditor editor(twoRobots());
  const auto next = editor.nextRobot({{0.2, 0.2}});
  ASSERT_TRUE(next);
  EXPECT_EQ(next->id, RobotId{3}) << "the first colour without a robot";
  EXPECT_EQ(next->port, "emulated");
  EXPECT_EQ(next->controller, editor.experiment().robots[0].controller) << "the first robot's controller";
  ASSERT_TRUE(next->initial_pose);
  EXPECT_NEAR(next->initial_pose->x_m, 1.8, 1e-9);
  editor.addRobot(*next);
  ASSERT_EQ(editor.experiment().robots.size(), 3U);
  EXPECT_NE(editor.robot(RobotId{3}), nullptr);
  EXPECT_THROW(editor.addRobot(*next), InvalidArgument) << "an id used already";
  ExperimentRobot stray = *next;
  stray.id = RobotId{42};
  EXPECT_THROW(editor.addRobot(stray), ConfigError) << "no marker colour for it";
  ExperimentRobot outside = *next;
  outside.id = RobotId{4};
  outside.initial_pose = Pose2D{5.0, 1.0, 0.0};
  EXPECT_THROW(editor.addRobot(outside), ConfigError);
  EXPECT_TRUE(editor.removeRobot(RobotId{1}));
  EXPECT_FALSE(editor.removeRobot(RobotId{1}));
  editor.keepOnly({RobotId{3}});
  ASSERT_EQ(editor.experiment().robots.size(), 1U);
  EXPECT_EQ(editor.experiment().robots[0].id, RobotId{3});
}

TEST(ExperimentEditor, EveryColourInUseLeavesNoNextRobot) {
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  ASSERT_EQ(e.robots.size(), e.vision.robots.size());
  EXPECT_FALSE(ExperimentEditor(e).nextRobot({}));
  Experiment camera = loadExperiment(morepucks::test::sourcePath("config/experiments/real-arena-template.json"));
  const auto next = ExperimentEditor(camera).nextRobot({});
  ASSERT_TRUE(next);
  EXPECT_EQ(next->port, "none") << "no link for a robot added by hand to a camera experiment";
}

TEST(ExperimentEditor, ControllersAndParametersAreCheckedAsTheFileIs) {
  ExperimentEditor editor(twoRobots());
  const auto params = control::ControllerRegistry::instance().resolve("go_to_goal", {{"goal_x_m", 1.25}});
  ASSERT_TRUE(editor.setController(RobotId{2}, "go_to_goal", params));
  EXPECT_EQ(editor.robot(RobotId{2})->controller, "go_to_goal");
  EXPECT_DOUBLE_EQ(editor.robot(RobotId{2})->params.real("goal_x_m"), 1.25);
  EXPECT_FALSE(editor.setController(RobotId{9}, "go_to_goal", params));
  EXPECT_ANY_THROW(editor.setController(RobotId{1}, "no_such_controller", params));
  EXPECT_EQ(editor.robot(RobotId{1})->controller, "consensus_rendezvous") << "unchanged after a refusal";
}

TEST(ExperimentEditor, WidgetsColoursCornersAndCamera) {
  ExperimentEditor editor(twoRobots());
  const std::vector<WidgetKind> two{WidgetKind::odometry, WidgetKind::control};
  ASSERT_TRUE(editor.setWidgets(RobotId{1}, two));
  EXPECT_EQ(editor.robot(RobotId{1})->widgets, two);
  EXPECT_FALSE(editor.setWidgets(RobotId{9}, {}));
  EXPECT_THROW(editor.setWidgets(RobotId{1}, {WidgetKind::control, WidgetKind::control}), InvalidArgument);
  // the one string table, both ways
  EXPECT_EQ(widgetKindNames(), (std::vector<std::string>{"communication", "odometry", "control"}));
  for (const WidgetKind kind : kWidgetKinds) EXPECT_EQ(widgetKindFromString(toString(kind)), kind);
  EXPECT_FALSE(widgetKindFromString("plots").has_value());
  const vision::ColorModel red{{200, 20, 20}, {6, 6, 6}};
  ASSERT_TRUE(editor.setColour(RobotId{2}, red));
  EXPECT_EQ(editor.experiment().vision.robots[1].color.mean, red.mean);
  EXPECT_FALSE(editor.setColour(RobotId{42}, red));
  editor.setImageCorners({Vec2{21, 464}, Vec2{619, 466}, Vec2{621, 14}, Vec2{19, 16}});
  EXPECT_EQ(editor.experiment().vision.image_corners_px[1].x, 619);
  EXPECT_THROW(editor.setImageCorners({Vec2{21, 464}, Vec2{621, 14}, Vec2{619, 466}, Vec2{19, 16}}), ConfigError)
      << "not a convex quadrilateral in order";
  EXPECT_EQ(editor.experiment().vision.image_corners_px[1].x, 619) << "unchanged after a refusal";
  vision::CameraSettings s;
  s.white_balance_k = 4300;
  EXPECT_FALSE(editor.setCameraSettings(s)) << "the simulated source has no camera";
  ExperimentEditor camera(loadExperiment(morepucks::test::sourcePath("config/experiments/real-arena-template.json")));
  ASSERT_TRUE(camera.setCameraSettings(s));
  EXPECT_EQ(camera.experiment().camera.white_balance_k, 4300);
  camera.setRecordVideo(false, true);
  EXPECT_FALSE(camera.experiment().record.video);
  EXPECT_TRUE(camera.experiment().record.video_overlay);
}

}  // namespace
}  // namespace morepucks::app
