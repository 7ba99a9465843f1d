// SPDX-License-Identifier: GPL-3.0-or-later
// Editing a scenario file as `morepucks-cli edit` edits an experiment: robots added and removed,
// controllers and parameters. The edits go to the document, so what the file leaves to chance
// (random starts, random obstacles) stays so; every edit is read back by the scenario reader.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/control/parameters.hpp"
#include "morepucks/sim/scenario.hpp"

namespace morepucks::app {

class ScenarioEditor {
 public:
  /// @throws ConfigError when `document` (read from `path`) is not a valid scenario.
  ScenarioEditor(nlohmann::json document, std::string path);

  /// The scenario as the edited document reads.
  const sim::Scenario& scenario() const { return scenario_; }
  /// The edited document, its plugin paths absolute (it reads back from any folder).
  nlohmann::json document() const;

  /// false when there is no such robot. @throws InvalidArgument for a robot placed by
  /// "random_start" (its group's count says how many there are), or the last robot.
  bool removeRobot(RobotId id);
  /// Adds `count` robots to "robots": the next unused ids, at app::freeSpot of the robots already
  /// placed, heading along +x, running the defaults' controller. The random_start groups keep their
  /// ids (their first_id is pinned) but their draws now keep clear of the added robots.
  /// @throws InvalidArgument without a "defaults"/"controller"; ConfigError when the scenario refuses them.
  void addRobots(int count);
  /// false when there is no such robot. @throws InvalidArgument for a robot placed by
  /// "random_start"; ConfigError when the controller refuses the parameters in this scenario.
  bool setController(RobotId id, const std::string& name, const control::ParamSet& params);

 private:
  /// The index of robot `id` in "robots"; -1 when it has none there. @throws InvalidArgument when
  /// the robot exists but comes from "random_start" (`what` names the edit).
  int listedIndex(RobotId id, const char* what) const;
  /// Reads `candidate` back and, when the scenario reader takes it, keeps it.
  void commit(nlohmann::json candidate);

  nlohmann::json document_;
  std::string path_;
  sim::Scenario scenario_;
};

}  // namespace morepucks::app
