// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli edit: the experiment editor from the command line, checked on the written JSON.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace morepucks {
namespace {

TEST(CliEdit, RemovesAddsAndReconfiguresRobots) {
  test::TempDir dir;
  const std::string cmd =
      test::binaryPath("morepucks-cli") + " edit --experiment " +
      test::sourcePath("config/experiments/sim-formation.json") + " --out " + dir.file("edited.json") +
      " --remove-robot 2 --controller 1=go_to_goal --param 1:goal_x_m=1.25 --widgets 3=odometry" + " 2>&1";
  const auto r = test::runCommand(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(test::readFile(dir.file("edited.json")));
  std::map<int, nlohmann::json> robots;
  for (const auto& robot : doc.at("robots")) robots[robot.at("id").get<int>()] = robot;
  EXPECT_EQ(robots.count(2), 0U);
  EXPECT_EQ(robots.at(1).at("controller").at("name"), "go_to_goal");
  EXPECT_EQ(robots.at(1).at("controller").at("params").at("goal_x_m").get<double>(), 1.25);
  EXPECT_EQ(robots.at(3).at("widgets"), nlohmann::json::array({"odometry"}));

  const auto added =
      test::runCommand(test::binaryPath("morepucks-cli") + " edit --experiment " + dir.file("edited.json") + " --out " +
                       dir.file("more.json") + " --add-robots 1 2>&1");
  ASSERT_EQ(added.exit_code, 0) << added.output;
  const auto more = nlohmann::json::parse(test::readFile(dir.file("more.json")));
  EXPECT_EQ(more.at("robots").size(), doc.at("robots").size() + 1);
  EXPECT_EQ(more.at("robots").back().at("port"), "emulated");

  const auto bad =
      test::runCommand(test::binaryPath("morepucks-cli") + " edit --experiment " + dir.file("edited.json") + " --out " +
                       dir.file("bad.json") + " --param 1:goal_x_m=50 2>&1");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("goal_x_m"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace morepucks

namespace morepucks {
namespace {

// edit on a scenario (told from its content): the listed robots edited, random starts kept, the
// result a scenario that simulate runs; widgets (an experiment's) refused in one line.
TEST(CliEdit, EditsAScenarioAsAScenario) {
  test::TempDir dir;
  const std::string cli = test::binaryPath("morepucks-cli");
  const auto r = test::runCommand(cli + " edit --experiment " + test::sourcePath("config/scenarios/rendezvous.json") +
                                  " --out " + dir.file("more.json") + " --add-robots 2 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("10 robots (scenario)"), std::string::npos) << r.output;
  const auto doc = nlohmann::json::parse(test::readFile(dir.file("more.json")));
  EXPECT_EQ(doc.at("random_start").at("first_id"), 1) << "the random robots keep their ids 1 to 8";
  EXPECT_FALSE(doc.contains("vision")) << "still a scenario";
  ASSERT_EQ(doc.at("robots").size(), 2U);
  const auto edited =
      test::runCommand(cli + " edit --experiment " + dir.file("more.json") + " --out " + dir.file("edited.json") +
                       " --remove-robot 9 --controller 10=go_to_goal --param 10:goal_x_m=1.5 2>&1");
  ASSERT_EQ(edited.exit_code, 0) << edited.output;
  const auto e = nlohmann::json::parse(test::readFile(dir.file("edited.json")));
  ASSERT_EQ(e.at("robots").size(), 1U);
  EXPECT_EQ(e.at("robots")[0].at("controller").at("params").at("goal_x_m"), 1.5);
  const auto sim = test::runCommand(cli + " simulate --no-progress --no-plot --duration 2 --scenario " +
                                    dir.file("edited.json") + " --out " + dir.file("run") + " 2>&1");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  EXPECT_EQ(nlohmann::json::parse(test::readFile(dir.file("run/metrics.json"))).at("robots"), 9);

  const auto widgets = test::runCommand(cli + " edit --experiment " + dir.file("edited.json") + " --out " +
                                        dir.file("w.json") + " --widgets 10=control 2>&1");
  EXPECT_EQ(widgets.exit_code, 1);
  EXPECT_NE(widgets.output.find("is a scenario, which has no GUI widgets"), std::string::npos) << widgets.output;
  const auto random = test::runCommand(cli + " edit --experiment " + dir.file("edited.json") + " --out " +
                                       dir.file("w.json") + " --remove-robot 3 2>&1");
  EXPECT_EQ(random.exit_code, 1);
  EXPECT_NE(random.output.find("robot 3 is placed by the scenario's random_start"), std::string::npos) << random.output;
}

}  // namespace
}  // namespace morepucks
