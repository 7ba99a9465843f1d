// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

#include "app_test_util.hpp"

namespace morepucks::app {
namespace {

TEST(Experiment, ShippedExperimentsLoad) {
  for (const char* name : {"sim-rendezvous", "sim-formation", "real-arena-template"}) {
    const Experiment e =
        loadExperiment(morepucks::test::sourcePath(std::string("config/experiments/") + name + ".json"));
    EXPECT_FALSE(e.robots.empty()) << name;
    EXPECT_EQ(e.vision.robots.size(), 8U) << name;
    EXPECT_TRUE(experimentToJson(e).at("vision").is_object()) << "the vision config is recorded inline";
  }
  const Experiment sim = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  EXPECT_EQ(sim.source, SourceKind::simulated);
  EXPECT_EQ(sim.robots.size(), 8U);
  EXPECT_EQ(sim.robots[0].port, "emulated");
  const Experiment real = loadExperiment(morepucks::test::sourcePath("config/experiments/real-arena-template.json"));
  EXPECT_EQ(real.source, SourceKind::camera);
  EXPECT_EQ(real.robots[2].port, "/dev/rfcomm2");
  EXPECT_EQ(real.camera.auto_white_balance, std::optional<bool>(false));
}

struct Bad {
  const char* robots;
  const char* extra;
  const char* message;
};

class BadExperiment : public ::testing::TestWithParam<Bad> {};

TEST_P(BadExperiment, NamesTheFieldAndTheExpectation) {
  MOREPUCKS_EXPECT_THROW_WITH(test::simExperiment(GetParam().robots, GetParam().extra), ConfigError,
                              GetParam().message);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadExperiment,
    ::testing::Values(
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}}])", R"("duratoin_s": 5)",
            "test.json: /duratoin_s: unknown field"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}}])", R"("name": "../x")",
            "test.json: /name: expected a name usable as one folder name"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}}])", R"("name": "/tmp/x")",
            "test.json: /name: expected a name usable as one folder name"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}}])", R"("name": "..")",
            "test.json: /name: expected a name usable as one folder name"},
        Bad{R"([{"id": 42, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}}])", "",
            "/robots/0/id: robot 42 has no marker colour"},
        Bad{R"([{"id": 1, "controller": {"name": "stop"}}])", "",
            "/robots/0: simulated robots need an \"initial_pose\""},
        Bad{R"([{"id": 1, "initial_pose": [5, 1, 0], "controller": {"name": "stop"}}])", "",
            "/robots/0/initial_pose: initial pose lies outside the arena"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "nope"}}])", "",
            "/robots/0/controller/name: expected the name of a registered controller"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "go_to_goal", "params": {"gain_1_s": -2}}}])",
            "", "/robots/0/controller/params/gain_1_s"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}},
               {"id": 1, "initial_pose": [0.5, 1, 0], "controller": {"name": "stop"}}])",
            "", "/robots/1/id: robot id 1 is used twice"},
        Bad{R"([])", "", "/robots: expected an array of at least 1 elements"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}, "widgets": ["plots"]}])", "",
            "/robots/0/widgets/0: expected one of"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}, "widgets": ["control", "control"]}])",
            "", "/robots/0/widgets/1: widget \"control\" is listed twice"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "controller": {"name": "stop"}}])", R"("control": {"rate_hz": 0})",
            "/control/rate_hz: expected a number in"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "radio": "wifi", "firmware": "gctronic", "controller": {"name": "stop"}}])",
            "", "/robots/0/radio: the e-puck 1 has no Wi-Fi"},
        Bad{R"([{"id": 1, "initial_pose": [1, 1, 0], "firmware": "epuck3", "controller": {"name": "stop"}}])", "",
            "/robots/0/firmware: expected one of"},
        Bad{R"([{"id": 1, "initial_pose": [0.2, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}},
{"id": 2, "initial_pose": [0.4, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}},
{"id": 3, "initial_pose": [0.6, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}},
{"id": 4, "initial_pose": [0.8, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}},
{"id": 5, "initial_pose": [1.0, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}},
{"id": 6, "initial_pose": [1.2, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}},
{"id": 7, "initial_pose": [1.4, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}},
{"id": 8, "initial_pose": [1.6, 0.5, 0], "adapter": "hci0", "controller": {"name": "stop"}}])",
            "", "/robots/7/adapter: adapter hci0 already serves 7 robots"}));

TEST(Experiment, EmulatedPortsNeedTheSimulatedSource) {
  const std::string text = R"({"source": {"type": "camera"}, "vision": ")" +
                           morepucks::test::sourcePath("config/arenas/sim-arena-640.json") +
                           R"(", "robots": [{"id": 1, "port": "emulated", "controller": {"name": "stop"}}]})";
  MOREPUCKS_EXPECT_THROW_WITH(parseExperiment(text, "x.json", ""), ConfigError,
                              "/robots/0/port: \"emulated\" robots need the simulated source");
  const std::string no_port = R"({"source": {"type": "camera"}, "vision": ")" +
                              morepucks::test::sourcePath("config/arenas/sim-arena-640.json") +
                              R"(", "robots": [{"id": 1, "controller": {"name": "stop"}}]})";
  MOREPUCKS_EXPECT_THROW_WITH(parseExperiment(no_port, "x.json", ""), ConfigError, "serial port is required");
  MOREPUCKS_EXPECT_THROW_WITH(loadExperiment("/no/such/experiment.json"), ConfigError, "/no/such/experiment.json");
}

TEST(Experiment, SaveLoadRoundTripKeepsRobotsControllersAndParameters) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  e.robots[2].controller = "go_to_goal";
  e.robots[2].params = control::ControllerRegistry::instance().resolve("go_to_goal", {{"goal_x_m", 1.25}});
  e.robots.pop_back();
  e.robots[1].widgets = {WidgetKind::control};
  saveExperiment(e, dir.file("saved.json"));
  const Experiment back = loadExperiment(dir.file("saved.json"));
  ASSERT_EQ(back.robots.size(), e.robots.size());
  for (std::size_t i = 0; i < e.robots.size(); ++i) {
    EXPECT_EQ(back.robots[i].id, e.robots[i].id);
    EXPECT_EQ(back.robots[i].controller, e.robots[i].controller);
    EXPECT_EQ(back.robots[i].params.toJson(), e.robots[i].params.toJson());
    EXPECT_EQ(*back.robots[i].initial_pose, *e.robots[i].initial_pose);
  }
  EXPECT_DOUBLE_EQ(back.robots[2].params.real("goal_x_m"), 1.25);
  EXPECT_EQ(back.robots[0].widgets.size(), 3U) << "every widget by default";
  EXPECT_EQ(back.robots[1].widgets, std::vector<WidgetKind>{WidgetKind::control});
  EXPECT_EQ(experimentToJson(back).at("robots")[1].at("widgets"), nlohmann::json::array({"control"}));
  EXPECT_EQ(back.vision.robots.size(), e.vision.robots.size()) << "the vision config travels inline";
  EXPECT_EQ(back.control_rate_hz, e.control_rate_hz);
}

TEST(Experiment, TheSimulatedFaultsReadAndWriteBack) {
  morepucks::test::TempDir dir;
  Experiment e = loadExperiment(morepucks::test::sourcePath("config/experiments/sim-rendezvous.json"));
  EXPECT_EQ(e.simulation.reply_loss_probability, 0.0);
  EXPECT_TRUE(e.simulation.camera_stalls.empty());
  e.simulation.reply_loss_probability = 0.05;
  e.simulation.camera_stalls = {{10.0, 1.0}, {20.0, 0.5}};
  saveExperiment(e, dir.file("saved.json"));
  const Experiment back = loadExperiment(dir.file("saved.json"));
  EXPECT_EQ(back.simulation.reply_loss_probability, 0.05);
  ASSERT_EQ(back.simulation.camera_stalls.size(), 2U);
  EXPECT_EQ(back.simulation.camera_stalls[1].t_s, 20.0);
  EXPECT_EQ(back.simulation.camera_stalls[1].duration_s, 0.5);
  nlohmann::json doc = experimentToJson(e);
  doc["simulation"]["reply_loss_probability"] = 1.5;
  MOREPUCKS_EXPECT_THROW_WITH(parseExperiment(doc.dump(), "x.json", dir.path().string()), ConfigError,
                              "/simulation/reply_loss_probability");
  doc["simulation"]["reply_loss_probability"] = 0.0;
  doc["simulation"]["camera_stalls"] = {{{"t_s", 1.0}, {"for_s", 1.0}}};
  MOREPUCKS_EXPECT_THROW_WITH(parseExperiment(doc.dump(), "x.json", dir.path().string()), ConfigError, "for_s");
}

}  // namespace
}  // namespace morepucks::app
