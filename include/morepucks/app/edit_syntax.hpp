// SPDX-License-Identifier: GPL-3.0-or-later
// The command line's edit syntax (`edit --controller ID=NAME`, `--param ID:NAME=VALUE`,
// `--widgets ID=LIST`) read and applied to an experiment or a scenario editor, every malformed
// argument or unknown robot an InvalidArgument naming the option and the text.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "morepucks/app/experiment_editor.hpp"
#include "morepucks/app/scenario_editor.hpp"

namespace morepucks::app {

/// "ID<sep>REST" -> (ID, REST), REST not empty. @throws InvalidArgument naming `option`
std::pair<RobotId, std::string> splitRobotArg(const std::string& text, char sep, const char* option);

/// `params` of `controller` with NAME=VALUE of `assignment` set (VALUE as JSON; a bare word is a
/// string), checked against the controller's specs; `arg` is the whole argument, for messages.
/// @throws InvalidArgument, ConfigError, ParameterError
control::ParamSet withParamAssigned(const std::string& controller, const control::ParamSet& params,
                                    const std::string& assignment, const std::string& arg);

/// "communication,odometry" -> the widgets. @throws InvalidArgument naming an unknown one
std::vector<WidgetKind> parseWidgetList(const std::string& list);

/// Which option an argument came with.
enum class EditOption { controller, param, widgets };

/// Applies one option's argument to an experiment. @throws InvalidArgument, ConfigError, ParameterError
void applyEdit(ExperimentEditor& editor, EditOption option, const std::string& arg);

/// The same on a scenario (which has no widgets: InvalidArgument).
void applyEdit(ScenarioEditor& editor, EditOption option, const std::string& arg);

}  // namespace morepucks::app
