// SPDX-License-Identifier: GPL-3.0-or-later
// The one serialiser: experimentToJson() reads back (parseExperiment) to an experiment equal field
// by field, for every shipped experiment and for one that uses every optional part of the format.
// (The run folder's experiment.json, written at Start: test_run_record.cpp.)
#include <filesystem>

#include <gtest/gtest.h>

#include "morepucks/app/runtime.hpp"
#include "morepucks/control/registry.hpp"

#include "app_test_util.hpp"
#include "same_experiment.hpp"

namespace morepucks::app {
namespace {

using test::expectSameExperiment;

Experiment readBack(const Experiment& e) {
  return parseExperiment(experimentToJson(e).dump(2), "written.json", "");
}

class ShippedExperiment : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedExperiment, WritesADocumentThatReadsBackEqual) {
  const Experiment e =
      loadExperiment(morepucks::test::sourcePath(std::string("config/experiments/") + GetParam() + ".json"));
  const Experiment back = readBack(e);
  expectSameExperiment(e, back);
  EXPECT_EQ(experimentToJson(back), experimentToJson(e)) << "and writes the same document again";
}

INSTANTIATE_TEST_SUITE_P(Files, ShippedExperiment,
                         ::testing::Values("sim-rendezvous", "sim-rendezvous-1280", "sim-formation",
                                           "real-arena-template", "thesis-connectivity", "thesis-curve",
                                           "thesis-polygon", "thesis-weighted-square"));

TEST(ExperimentJson, EveryOptionalPartReadsBackEqual) {
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/real-arena-template.json"));
  e.description = "all of it";
  e.camera.exposure = 120.5;
  e.camera.gain = 3.0;
  e.camera.auto_exposure = false;
  e.vision.camera.camera_matrix = std::array<double, 9>{600, 0, 320, 0, 610, 240, 0, 0, 1};
  e.vision.camera.distortion = {0.1, -0.05, 0.001, 0.002, 0.01};
  e.vision.tracking.localizer = vision::LocalizerMethod::corners;
  e.vision.robots[1].triangle = vision::TriangleShade::black;
  e.vision.arena.obstacles.emplace_back(CircleObstacle{{1.6, 1.1}, 0.08});
  e.vision.arena.obstacles.emplace_back(PolygonObstacle{Polygon{{{0.5, 0.5}, {0.7, 0.5}, {0.6, 0.7}}}});
  e.channel.sensing_range_m = 0.6;
  e.channel.communication_range_m = 0.9;
  e.channel.symmetric_loss = true;
  e.geometry.add("c", ClosedCurve::circle({1.0, 0.75}, 0.5));
  e.geometry.add("e", ClosedCurve::ellipse({1.0, 0.75}, 0.6, 0.4, 0.3));
  e.geometry.add("s",
                 ClosedCurve::bspline({{0.5, 0.5}, {1.5, 0.5}, {1.5, 1.0}, {0.5, 1.0}}, BSplineFit::control_points));
  e.geometry.add("l", ClosedCurve::polyline({{0.5, 0.5}, {1.5, 0.5}, {1.0, 1.2}}));
  e.geometry.add("p", Polygon{{{0.2, 0.2}, {0.4, 0.2}, {0.3, 0.4}}});
  e.geometry.add("pts", PointSet{{0.1, 0.2}, {0.3, 0.4}});
  e.safety.stop_on_degraded_link = false;
  e.record.video_overlay = true;
  e.simulation.seed = 77;
  e.simulation.reply_loss_probability = 0.05;
  e.simulation.camera_stalls = {{12.0, 1.0}, {30.5, 0.25}};
  e.robots[0].initial_pose = Pose2D{0.5, 0.6, -1.0};
  e.robots[0].model.lookahead_m = 0.05;  // another look-ahead than the others': the filter must be off
  e.safety_filter = {false, 0.12, 500.0, false, true, false};
  e.success = sim::SuccessCriterion{"safety_stops", "<=", 0.0};
  expectSameExperiment(e, readBack(e));

  Experiment video = e;
  video.source = SourceKind::video;
  video.camera = {};
  video.video_path = "/data/run.avi";
  video.video_pacing = vision::Pacing::as_fast_as_possible;
  expectSameExperiment(video, readBack(video));
}

TEST(ExperimentJson, UnlimitedRangesAreLeftOutAndOneThatCannotBeWrittenIsRefused) {
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.channel = {};
  const nlohmann::json doc = experimentToJson(e);
  EXPECT_FALSE(doc["channel"].contains("sensing_range_m"));
  EXPECT_FALSE(doc["channel"].contains("communication_range_m"));
  expectSameExperiment(e, readBack(e));
  e.channel.sensing_range_m = 0.5;  // and the communication range unlimited: JSON cannot say it
  EXPECT_THROW((void)experimentToJson(e), InvalidArgument);
}

TEST(ExperimentJson, StartRefusesARecordWithOtherRobots) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.robots.resize(2);
  Runtime rt(e, dir.file("run"));
  Experiment other = e;
  other.robots.pop_back();
  EXPECT_THROW(rt.start(other), InvalidArgument);
  EXPECT_EQ(rt.state(), RuntimeState::ready);
}

}  // namespace
}  // namespace morepucks::app
