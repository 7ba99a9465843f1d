// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli edit --experiment FILE --out FILE [--remove-robot ID]... [--add-robots N]
//   [--controller ID=NAME]... [--param ID:NAME=VALUE]... [--widgets ID=LIST]...
// The GUI's experiment edits from the command line, through app::ExperimentEditor; on a scenario
// (told from the file's content) the same edits but widgets, through app::ScenarioEditor.
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "morepucks/app/edit_syntax.hpp"
#include "morepucks/app/experiment_editor.hpp"
#include "morepucks/app/run_description.hpp"
#include "morepucks/app/scenario_editor.hpp"
#include "morepucks/log/atomic_file.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

namespace {

struct EditArgs {
  std::string experiment;
  std::string out;
  int add_robots = 0;
  std::vector<int> remove;
  std::vector<std::string> controllers;
  std::vector<std::string> params;
  std::vector<std::string> widgets;
};

void addRobots(app::ExperimentEditor& editor, int count) {
  for (int i = 0; i < count; ++i) {
    std::vector<Vec2> taken;  // no snapshot here: the robots' initial poses
    for (const auto& r : editor.experiment().robots) {
      if (r.initial_pose) {
        taken.push_back(r.initial_pose->position());
      }
    }
    const auto next = editor.nextRobot(taken);
    if (!next) {
      throw InvalidArgument(fmt::format("--add-robots {}: every marker colour of the vision config is in use", count));
    }
    editor.addRobot(*next);
  }
}

/// A scenario's edits: robots, controllers and parameters (a scenario has no widgets).
int editScenario(const EditArgs& a, const nlohmann::json& document) {
  if (!a.widgets.empty()) {
    throw InvalidArgument(
        fmt::format("--widgets: {} is a scenario, which has no GUI widgets (an experiment has)", a.experiment));
  }
  app::ScenarioEditor editor(document, a.experiment);
  for (const int id : a.remove) {
    if (!editor.removeRobot(RobotId{id})) {
      throw InvalidArgument(fmt::format("--remove-robot: the scenario has no robot {}", id));
    }
  }
  editor.addRobots(a.add_robots);
  for (const auto& c : a.controllers) {
    app::applyEdit(editor, app::EditOption::controller, c);
  }
  for (const auto& p : a.params) {
    app::applyEdit(editor, app::EditOption::param, p);
  }
  log::writeFileAtomically(a.out, editor.document().dump(2) + "\n");
  fmt::print("{}: {} robots (scenario)\n", a.out, editor.scenario().robots.size());
  return 0;
}

int edit(const EditArgs& a) {
  const nlohmann::json document = JsonDocument::loadFile(a.experiment).root().raw();
  if (app::runKindOf(document) == app::RunKind::scenario) {
    return editScenario(a, document);
  }
  app::ExperimentEditor editor(
      app::parseExperiment(document.dump(), a.experiment, std::filesystem::path(a.experiment).parent_path().string()));
  for (const int id : a.remove) {
    if (!editor.removeRobot(RobotId{id})) {
      throw InvalidArgument(fmt::format("--remove-robot: the experiment has no robot {}", id));
    }
  }
  addRobots(editor, a.add_robots);
  for (const auto& c : a.controllers) {
    app::applyEdit(editor, app::EditOption::controller, c);
  }
  for (const auto& p : a.params) {
    app::applyEdit(editor, app::EditOption::param, p);
  }
  for (const auto& w : a.widgets) {
    app::applyEdit(editor, app::EditOption::widgets, w);
  }
  if (editor.experiment().robots.empty()) {
    throw InvalidArgument("an experiment needs at least one robot");
  }
  app::saveExperiment(editor.experiment(), a.out);
  fmt::print("{}: {} robots\n", a.out, editor.experiment().robots.size());
  return 0;
}

}  // namespace

void addEditCommand(CLI::App& app, CommandList& commands) {
  auto* sub =
      app.add_subcommand("edit", "Edit an experiment (as the GUI does) or a scenario file and write the result");
  auto a = std::make_shared<EditArgs>();
  sub->add_option("--experiment", a->experiment, "Experiment (or scenario) JSON to start from")
      ->required()
      ->check(inputFile());
  sub->add_option("--out", a->out, "Where to write the edited experiment")->required();
  sub->add_option("--remove-robot", a->remove, "Remove robot ID (repeatable)");
  sub->add_option("--add-robots", a->add_robots, "Add N robots: the next unused marker colours, at free spots");
  sub->add_option("--controller", a->controllers, "ID=NAME: robot ID runs NAME with its default parameters");
  sub->add_option("--param", a->params, "ID:NAME=VALUE: one parameter of robot ID's controller (VALUE as JSON)");
  sub->add_option("--widgets", a->widgets, "ID=LIST: robot ID's GUI widgets (communication,odometry,control)");
  auto loadPlugins = addPluginsOption(*sub);
  commands.push_back({sub, [a, loadPlugins]() {
                        loadPlugins();
                        return edit(*a);
                      }});
}

}  // namespace morepucks::cli
