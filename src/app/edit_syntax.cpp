// SPDX-License-Identifier: GPL-3.0-or-later
// The command line's edit syntax read and applied to the editors (see edit_syntax.hpp).
#include "morepucks/app/edit_syntax.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::app {

namespace {

const char* optionName(EditOption option) {
  switch (option) {
    case EditOption::controller: return "--controller";
    case EditOption::param: return "--param";
    case EditOption::widgets: return "--widgets";
  }
  return "--?";
}

[[noreturn]] void noRobot(EditOption option, const char* what, RobotId id) {
  throw InvalidArgument(fmt::format("{}: the {} has no robot {}", optionName(option), what, id.value));
}

control::ParamSet resolved(const std::string& name) {
  return control::ControllerRegistry::instance().resolve(name, {});
}

}  // namespace

std::pair<RobotId, std::string> splitRobotArg(const std::string& text, char sep, const char* option) {
  const auto at = text.find(sep);
  try {
    std::size_t used = 0;
    const int id = at == std::string::npos ? 0 : std::stoi(text.substr(0, at), &used);
    if (at != std::string::npos && used == at && at + 1 < text.size()) {
      return {RobotId{id}, text.substr(at + 1)};
    }
  } catch (const std::exception&) {  // NOLINT(bugprone-empty-catch): reported below
  }
  throw InvalidArgument(fmt::format("{} expects ID{}..., got \"{}\"", option, sep, text));
}

control::ParamSet withParamAssigned(const std::string& controller, const control::ParamSet& params,
                                    const std::string& assignment, const std::string& arg) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InvalidArgument(fmt::format("--param expects ID:NAME=VALUE, got \"{}\"", arg));
  }
  nlohmann::json values = params.toJson();
  const std::string text = assignment.substr(eq + 1);
  nlohmann::json value = nlohmann::json::parse(text, nullptr, false);
  values[assignment.substr(0, eq)] = value.is_discarded() ? nlohmann::json(text) : value;
  const auto* info = control::ControllerRegistry::instance().find(controller);
  if (info == nullptr) {
    throw InvalidArgument(fmt::format("--param \"{}\": controller \"{}\" is not registered", arg, controller));
  }
  std::string text_values;
  try {
    text_values = values.dump();
  } catch (const nlohmann::json::exception&) {  // (fuzz_edit found it: bytes that are not UTF-8)
    throw InvalidArgument(fmt::format("--param \"{}\": not UTF-8 text", arg));
  }
  const JsonDocument doc = JsonDocument::parse(text_values, "--param");
  return control::ParamSet::fromJson(info->params, doc.root(), info->name);
}

std::vector<WidgetKind> parseWidgetList(const std::string& list) {
  std::vector<WidgetKind> widgets;
  for (std::size_t start = 0; start <= list.size();) {
    const auto comma = std::min(list.find(',', start), list.size());
    const std::string name = list.substr(start, comma - start);
    const auto kind = widgetKindFromString(name);
    if (!kind) {
      throw InvalidArgument(
          fmt::format("--widgets: unknown widget \"{}\" ({})", name, fmt::join(widgetKindNames(), ", ")));
    }
    widgets.push_back(*kind);
    start = comma + 1;
  }
  return widgets;
}

void applyEdit(ExperimentEditor& editor, EditOption option, const std::string& arg) {
  const char* name = optionName(option);
  const auto [id, rest] = splitRobotArg(arg, option == EditOption::param ? ':' : '=', name);
  const ExperimentRobot* robot = editor.robot(id);
  if (robot == nullptr) {
    noRobot(option, "experiment", id);
  }
  switch (option) {
    case EditOption::controller: editor.setController(id, rest, resolved(rest)); return;
    case EditOption::param: {
      const std::string controller = robot->controller;
      editor.setController(id, controller, withParamAssigned(controller, robot->params, rest, arg));
      return;
    }
    case EditOption::widgets: editor.setWidgets(id, parseWidgetList(rest)); return;
  }
}

void applyEdit(ScenarioEditor& editor, EditOption option, const std::string& arg) {
  const char* name = optionName(option);
  if (option == EditOption::widgets) {
    throw InvalidArgument("--widgets: a scenario has no GUI widgets (an experiment has)");
  }
  const auto [robot, rest] = splitRobotArg(arg, option == EditOption::param ? ':' : '=', name);
  const RobotId id = robot;  // (a binding a lambda can capture)
  const auto& robots = editor.scenario().robots;
  const auto r = std::find_if(robots.begin(), robots.end(), [&](const sim::RobotSpec& s) { return s.id == id; });
  if (r == robots.end()) {
    noRobot(option, "scenario", id);
  }
  if (option == EditOption::controller) {
    editor.setController(id, rest, resolved(rest));
  } else {
    const std::string controller = r->controller;
    editor.setController(id, controller, withParamAssigned(controller, r->params, rest, arg));
  }
}

}  // namespace morepucks::app
