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
