// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/scenario_editor.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "morepucks/app/experiment_editor.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::app {

ScenarioEditor::ScenarioEditor(nlohmann::json document, std::string path)
    : document_(std::move(document)), path_(std::move(path)), scenario_(sim::parseScenario(document_.dump(), path_)) {}

nlohmann::json ScenarioEditor::document() const {
  nlohmann::json out = document_;
  if (scenario_.document.contains("plugins")) {
    out["plugins"] = scenario_.document.at("plugins");
  }
  return out;
}

void ScenarioEditor::commit(nlohmann::json candidate) {
  scenario_ = sim::parseScenario(candidate.dump(), path_);
  document_ = std::move(candidate);
}

int ScenarioEditor::listedIndex(RobotId id, const char* what) const {
  if (document_.contains("robots")) {
    const auto& robots = document_.at("robots");
    for (std::size_t i = 0; i < robots.size(); ++i) {
      if (robots[i].value("id", -1) == id.value) {
        return static_cast<int>(i);
      }
    }
  }
  const bool exists = std::any_of(scenario_.robots.begin(), scenario_.robots.end(),
                                  [id](const sim::RobotSpec& r) { return r.id == id; });
  if (exists) {
    throw InvalidArgument(
        fmt::format("{}: robot {} is placed by the scenario's random_start; edit its group (count, "
                    "defaults) instead",
                    what, id.value));
  }
  return -1;
}

bool ScenarioEditor::removeRobot(RobotId id) {
  const int index = listedIndex(id, "--remove-robot");
  if (index < 0) {
    return false;
  }
  if (scenario_.robots.size() == 1) {
    throw InvalidArgument("a scenario needs at least one robot");
  }
  nlohmann::json candidate = document_;
  candidate.at("robots").erase(static_cast<std::size_t>(index));
  commit(std::move(candidate));
  return true;
}

namespace {

/// Gives every random_start group the first id it has now, so that robots added with the next ids
/// do not renumber the groups (an unset first_id follows the highest id listed). Left as they are
/// when some group already names its first_id.
void pinRandomStartIds(nlohmann::json& doc, const sim::Scenario& s) {
  if (!doc.contains("random_start")) {
    return;
  }
  nlohmann::json& rs = doc.at("random_start");
  std::vector<nlohmann::json*> groups;
  if (rs.is_array()) {
    for (auto& g : rs) groups.push_back(&g);
  } else {
    groups.push_back(&rs);
  }
  if (std::any_of(groups.begin(), groups.end(), [](const nlohmann::json* g) { return g->contains("first_id"); })) {
    return;
  }
  std::vector<int> listed;
  for (const auto& r : doc.value("robots", nlohmann::json::array())) listed.push_back(r.value("id", -1));
  std::vector<int> placed;  // the random robots' ids, in the order the groups took them
  for (const auto& r : s.robots) {
    if (std::find(listed.begin(), listed.end(), r.id.value) == listed.end()) placed.push_back(r.id.value);
  }
  std::sort(placed.begin(), placed.end());
  std::size_t next = 0;
  for (nlohmann::json* g : groups) {
    if (next < placed.size()) {
      (*g)["first_id"] = placed[next];
    }
    next += static_cast<std::size_t>(g->value("count", 8));
  }
}

}  // namespace

void ScenarioEditor::addRobots(int count) {
  if (count <= 0) {
    return;
  }
  if (!document_.contains("defaults") || !document_.at("defaults").contains("controller")) {
    throw InvalidArgument("--add-robots: the scenario has no defaults/controller for the robots it would add");
  }
  nlohmann::json candidate = document_;
  pinRandomStartIds(candidate, scenario_);
  std::vector<Vec2> taken;
  int next_id = 0;
  for (const auto& r : scenario_.robots) {
    taken.push_back(r.initial_pose.position());
    next_id = std::max(next_id, r.id.value);
  }
  for (int k = 0; k < count; ++k) {
    const Vec2 spot = freeSpot(scenario_.arena, taken);
    taken.push_back(spot);
    candidate["robots"].push_back({{"id", ++next_id}, {"pose", {spot.x, spot.y, 0.0}}});
  }
  commit(std::move(candidate));
}

bool ScenarioEditor::setController(RobotId id, const std::string& name, const control::ParamSet& params) {
  const int index = listedIndex(id, "--controller");
  if (index < 0) {
    return false;
  }
  nlohmann::json candidate = document_;
  candidate.at("robots").at(static_cast<std::size_t>(index))["controller"] = {{"name", name},
                                                                              {"params", params.toJson()}};
  commit(std::move(candidate));
  return true;
}

}  // namespace morepucks::app
