// SPDX-License-Identifier: GPL-3.0-or-later
// The run folder's experiment.json: written at Start from the experiment as edited (an
// app::ExperimentEditor), so the edits made before Start are in it. Runs emulated e-pucks (PTY).
#include <filesystem>

#include <gtest/gtest.h>

#include "morepucks/app/experiment_editor.hpp"
#include "morepucks/app/runtime.hpp"
#include "morepucks/control/registry.hpp"

#include "same_experiment.hpp"
#include "support/test_support.hpp"

namespace morepucks::app {
namespace {

using test::expectSameExperiment;

TEST(ExperimentJson, TheRunsExperimentJsonIsWrittenAtStartWithTheEditsMadeBefore) {
  morepucks::test::TempDir dir;
  Experiment loaded = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  loaded.robots.resize(2);
  loaded.duration_s = 0;
  ExperimentEditor editor(loaded);
  Runtime rt(editor.experiment(), dir.file("run"));
  // Before Start: a robot added, a controller changed, widgets and a colour edited.
  const auto next = editor.nextRobot({});
  ASSERT_TRUE(next);
  editor.addRobot(*next);
  rt.addRobot(*next);
  const auto params = control::ControllerRegistry::instance().resolve("go_to_goal", {{"goal_x_m", 1.25}});
  ASSERT_TRUE(editor.setController(RobotId{2}, "go_to_goal", params));
  ASSERT_TRUE(rt.setController(RobotId{2}, "go_to_goal", params));
  ASSERT_TRUE(editor.setWidgets(RobotId{1}, {WidgetKind::odometry}));
  ASSERT_TRUE(editor.setColour(RobotId{1}, {{200, 10, 10}, {5, 5, 5}}));
  EXPECT_FALSE(std::filesystem::exists(dir.file("run/experiment.json")));
  rt.start(editor.experiment());
  rt.stop();
  const Experiment recorded = loadExperiment(dir.file("run/experiment.json"));
  expectSameExperiment(editor.experiment(), recorded);
  ASSERT_EQ(recorded.robots.size(), 3U);
  EXPECT_EQ(recorded.robots[1].controller, "go_to_goal");
  EXPECT_EQ(recorded.robots[2].id, next->id);
  EXPECT_EQ(recorded.robots[0].widgets, std::vector<WidgetKind>{WidgetKind::odometry});
  EXPECT_EQ(recorded.vision.robots[0].color.mean, (vision::Rgb{200, 10, 10}));
}

}  // namespace
}  // namespace morepucks::app
