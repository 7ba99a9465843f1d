// SPDX-License-Identifier: GPL-3.0-or-later
// One description of a run: the kind told from the content, an experiment simulated without being
// rewritten (checked against the scenario one would write by hand), a scenario on the simulated
// arena (checked against the shipped simulated arena), and the refusals naming the robot.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "morepucks/app/run_description.hpp"
#include "morepucks/app/scenario_editor.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/sim/sim_runner.hpp"
#include "morepucks/vision/vision_config.hpp"

#include "app_test_util.hpp"
#include "support/test_support.hpp"

namespace morepucks::app {
namespace {

namespace fs = std::filesystem;

nlohmann::json readJson(const std::string& path) {
  return nlohmann::json::parse(morepucks::test::readFile(path));
}

TEST(RunDescription, TellsEveryShippedFileByItsContent) {
  int scenarios = 0;
  int experiments = 0;
  for (const auto& entry : fs::recursive_directory_iterator(morepucks::test::sourcePath("config/scenarios"))) {
    if (entry.path().extension() == ".json") {
      EXPECT_EQ(runKindOf(readJson(entry.path().string())), RunKind::scenario) << entry.path();
      ++scenarios;
    }
  }
  for (const auto& entry : fs::directory_iterator(morepucks::test::sourcePath("config/experiments"))) {
    if (entry.path().extension() == ".json") {
      EXPECT_EQ(runKindOf(readJson(entry.path().string())), RunKind::experiment) << entry.path();
      ++experiments;
    }
  }
  EXPECT_GT(scenarios, 10);
  EXPECT_GT(experiments, 5);
}

/// The scenario one writes by hand for an experiment on the simulated arena (docs/configuration.md's
/// fields, from the experiment file's own).
nlohmann::json handWrittenScenario(const nlohmann::json& e, const nlohmann::json& vision) {
  nlohmann::json s = {
      {"name", e.at("name")},
      {"arena", {{"width_m", vision.at("arena").at("width_m")}, {"height_m", vision.at("arena").at("height_m")}}},
      {"duration_s", e.at("duration_s")},
      {"control_period_s", 1.0 / e.at("control").at("rate_hz").get<double>()},
      {"seed", e.at("simulation").at("seed")},
      {"channel", e.at("channel")},
      {"safety_filter", e.value("safety_filter", nlohmann::json{{"enabled", true}})},  // on in experiments
      {"robots", nlohmann::json::array()}};
  for (const auto& r : e.at("robots")) {
    s["robots"].push_back({{"id", r.at("id")}, {"pose", r.at("initial_pose")}, {"controller", r.at("controller")}});
  }
  return s;
}

nlohmann::json simulate(const sim::Scenario& s, const std::string& dir) {
  sim::SimulationOptions o;
  o.out_dir = dir;
  o.progress = false;
  o.plot = false;
  o.console_log = false;
  nlohmann::json m = log::toJson(sim::runSimulation(s, o));
  for (const char* k : {"wall_time_s", "real_time_factor", "source"}) {
    m.erase(k);
  }
  return m;
}

TEST(RunDescription, AnExperimentSimulatesAsTheScenarioOneWouldWriteForIt) {
  const std::string path = morepucks::test::sourcePath("config/experiments/sim-formation.json");
  const nlohmann::json doc = readJson(path);
  const nlohmann::json vision = readJson(morepucks::test::sourcePath("config/arenas/sim-arena-640.json"));
  std::string note;
  const RunDescription run = loadRun(path, 5);
  ASSERT_EQ(run.kind, RunKind::experiment);
  sim::Scenario from_experiment = asScenario(run, &note);
  EXPECT_NE(note.find("not used"), std::string::npos) << note;
  EXPECT_EQ(from_experiment.seed, 5U) << "the seed override is the experiment's simulation seed";
  from_experiment.duration_s = 8.0;
  sim::Scenario by_hand = sim::parseScenario(handWrittenScenario(doc, vision).dump(), "by-hand.json", 5);
  by_hand.duration_s = 8.0;
  morepucks::test::TempDir dir;
  const nlohmann::json a = simulate(from_experiment, dir.file("a"));
  const nlohmann::json b = simulate(by_hand, dir.file("b"));
  EXPECT_TRUE(a == b) << "the metrics differ";
  EXPECT_TRUE(morepucks::test::readFile(dir.file("a/trajectory.csv")) ==
              morepucks::test::readFile(dir.file("b/trajectory.csv")));
  // scenario.json of the run is the experiment, whole: it reads back as one
  EXPECT_EQ(runKindOf(readJson(dir.file("a/scenario.json"))), RunKind::experiment);
  EXPECT_NO_THROW((void)loadRun(dir.file("a/scenario.json")));
}

TEST(RunDescription, AnExperimentTheSimulatorCannotPlaceIsRefusedNamingTheRobot) {
  const std::string robots = R"([{"id": 1, "initial_pose": [0.5, 0.5, 0], "controller": {"name": "go_to_goal"}},
                                 {"id": 2, "initial_pose": [1.0, 0.5, 0], "controller": {"name": "go_to_goal"}}])";
  RunDescription run;
  run.kind = RunKind::experiment;
  run.experiment = test::simExperiment(robots);
  run.experiment->robots[1].initial_pose.reset();  // as a camera experiment's robots are
  MOREPUCKS_EXPECT_THROW_WITH((void)asScenario(run), ConfigError, "/robots/1: robot 2 has no \"initial_pose\"");
  run.experiment = test::simExperiment(robots, R"("duration_s": 0)");
  MOREPUCKS_EXPECT_THROW_WITH((void)asScenario(run), ConfigError, "/duration_s: the simulator needs a finite duration");
}

TEST(RunDescription, AScenarioOnTheSimulatedArenaWearsItsMarkerColours) {
  const std::string path = morepucks::test::sourcePath("config/scenarios/rendezvous.json");
  const RunDescription run = loadRun(path, 3);
  ASSERT_EQ(run.kind, RunKind::scenario);
  const Experiment e = asExperiment(run);
  const vision::VisionConfig shipped =
      vision::loadVisionConfig(morepucks::test::sourcePath("config/arenas/sim-arena-640.json"));
  EXPECT_EQ(e.source, SourceKind::simulated);
  EXPECT_EQ(e.simulation.seed, 3U);
  EXPECT_DOUBLE_EQ(e.control_rate_hz, 1.0 / run.scenario->control_period_s);
  EXPECT_EQ(e.duration_s, run.scenario->duration_s);
  for (int k = 0; k < 4; ++k) {  // the shipped arena is the 2 m x 1.5 m one: its corners come out the same
    EXPECT_NEAR(e.vision.image_corners_px[k].x, shipped.image_corners_px[k].x, 1e-9) << k;
    EXPECT_NEAR(e.vision.image_corners_px[k].y, shipped.image_corners_px[k].y, 1e-9) << k;
  }
  ASSERT_EQ(e.robots.size(), run.scenario->robots.size());
  for (std::size_t i = 0; i < e.robots.size(); ++i) {
    const auto& spec = run.scenario->robots[i];
    EXPECT_EQ(e.robots[i].id, spec.id);
    EXPECT_EQ(e.robots[i].port, "emulated");
    EXPECT_EQ(*e.robots[i].initial_pose, spec.initial_pose);
    EXPECT_EQ(e.robots[i].params.toJson(), spec.params.toJson());
    const int v = e.vision.indexOf(spec.id);
    ASSERT_GE(v, 0);
    EXPECT_EQ(e.vision.robots[static_cast<std::size_t>(v)].color.mean, shipped.robots[i].color.mean) << "colour " << i;
  }
  // what it makes is an experiment file like any other: written and read back, the same
  const Experiment back = parseExperiment(experimentToJson(e).dump(), "back.json", "");
  EXPECT_EQ(experimentToJson(back), experimentToJson(e));
}

TEST(RunDescription, AnotherArenaIsFittedIntoTheCameraFrame) {
  const char* text =
      R"({"name": "wide", "arena": {"width_m": 3.0, "height_m": 1.0}, "stop_when": {"spread_below_m": 0.1},
    "robots": [{"id": 4, "pose": [0.5, 0.5, 0], "controller": {"name": "go_to_goal"}}]})";
  RunDescription run;
  run.scenario = sim::parseScenario(text, "wide.json");
  std::string note;
  const Experiment e = asExperiment(run, &note);
  EXPECT_EQ(note, "the simulated arena does not use the scenario's stop_when");
  const auto& c = e.vision.image_corners_px;
  EXPECT_NEAR(c[1].x - c[0].x, 600.0, 1e-9) << "the width fills the frame but for 20 px each side";
  EXPECT_NEAR((c[1].x - c[0].x) / (c[0].y - c[3].y), 3.0, 1e-9) << "square pixels";
  EXPECT_NEAR(0.5 * (c[0].y + c[3].y), 240.0, 1e-9) << "centred";
  EXPECT_EQ(e.vision.arena.width_m, 3.0);
  EXPECT_EQ(e.vision.robots.at(0).id, RobotId{4}) << "the first colour, worn by the scenario's robot 4";
}

TEST(RunDescription, AScenarioTheArenaCannotShowIsRefusedNamingTheRobot) {
  RunDescription run = loadRun(morepucks::test::sourcePath("config/scenarios/thesis/connectivity-lagrangian.json"));
  MOREPUCKS_EXPECT_THROW_WITH((void)asExperiment(run), ConfigError,
                              "/robots/0: robot 1 is a lagrangian model: the simulated arena shows e-pucks only");
  run.scenario = sim::parseScenario(R"({"defaults": {"controller": {"name": "consensus_rendezvous"}},
    "random_start": {"count": 9, "min_separation_m": 0.2}})",
                                    "nine.json");
  MOREPUCKS_EXPECT_THROW_WITH(
      (void)asExperiment(run), ConfigError,
      "nine.json: /robots/8: robot 9: the simulated arena has 8 distinct marker colours for 9 robots");
  run.scenario = sim::parseScenario(R"({"robots": [{"id": 1, "pose": [0.5, 0.5, 0], "active_from_s": 2,
    "controller": {"name": "go_to_goal"}}]})",
                                    "late.json");
  MOREPUCKS_EXPECT_THROW_WITH((void)asExperiment(run), ConfigError, "late.json: /robots/0: robot 1 joins or leaves");
}

TEST(ScenarioEditor, EditsTheListedRobotsAndKeepsWhatIsLeftToChance) {
  const nlohmann::json doc = {
      {"name", "mixed"},
      {"defaults", {{"controller", {{"name", "consensus_rendezvous"}}}}},
      {"robots", {{{"id", 1}, {"pose", {0.3, 0.3, 0.0}}}, {{"id", 2}, {"pose", {1.7, 1.2, 0.0}}}}},
      {"random_start", {{"count", 3}, {"first_id", 10}}}};
  ScenarioEditor editor(doc, "mixed.json");
  ASSERT_EQ(editor.scenario().robots.size(), 5U);
  EXPECT_TRUE(editor.removeRobot(RobotId{2}));
  EXPECT_FALSE(editor.removeRobot(RobotId{7}));
  MOREPUCKS_EXPECT_THROW_WITH((void)editor.removeRobot(RobotId{11}), InvalidArgument,
                              "robot 11 is placed by the scenario's random_start");
  editor.addRobots(2);
  ASSERT_EQ(editor.scenario().robots.size(), 6U);
  nlohmann::json pinned = doc.at("random_start");
  EXPECT_EQ(editor.document().at("random_start"), pinned) << "the random group stays random, its ids as they were";
  const nlohmann::json listed = editor.document().at("robots");
  ASSERT_EQ(listed.size(), 3U);
  EXPECT_EQ(listed[1].at("id"), 13) << "after the highest id";
  EXPECT_EQ(listed[2].at("id"), 14);
  EXPECT_NE(listed[1].at("pose"), listed[2].at("pose"));
  const auto& registry = control::ControllerRegistry::instance();
  EXPECT_TRUE(editor.setController(RobotId{1}, "go_to_goal", registry.resolve("go_to_goal", {{"goal_x_m", 1.25}})));
  EXPECT_EQ(editor.document().at("robots")[0].at("controller").at("params").at("goal_x_m"), 1.25);
  MOREPUCKS_EXPECT_THROW_WITH((void)editor.setController(RobotId{1}, "curve_tracking",
                                                         registry.resolve("curve_tracking", {{"curves", "nope"}})),
                              ConfigError,
                              "mixed.json: /robots/0/controller/params");  // a curve the scenario does not declare
  EXPECT_EQ(editor.document().at("robots")[0].at("controller").at("params").at("goal_x_m"), 1.25) << "and not kept";
}

}  // namespace
}  // namespace morepucks::app
