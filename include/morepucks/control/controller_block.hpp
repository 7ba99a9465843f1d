// SPDX-License-Identifier: GPL-3.0-or-later
// The one reader of a run description's controller block {"name": ..., "params": {...}} (scenarios,
// experiments, their defaults): the registered name, its parameters resolved, and the check that
// resets the controller once where it will run.
#pragma once

#include <optional>
#include <string>

#include "morepucks/control/controller.hpp"
#include "morepucks/control/parameters.hpp"
#include "morepucks/model/json_reader.hpp"

namespace morepucks::control {

struct ControllerBlock {
  std::string name;
  ParamSet params;                      ///< given ones and the declared defaults
  JsonNode where;                       ///< the block, for errors found later
  std::optional<JsonNode> params_node;  ///< the "params" object, when given
};

/// @throws ConfigError at "name" when no controller of that name is registered (listing those
/// that are), at a parameter the controller does not declare or takes another value.
ControllerBlock readControllerBlock(const JsonNode& node);

/// Builds the block's controller and resets it once in `context` (ControllerRegistry::check), so
/// that what only reset() can check fails when the file is read.
/// @throws ConfigError at the block's "params" (or the block) with reset()'s message.
void checkControllerBlock(const ControllerBlock& block, const ResetContext& context);

}  // namespace morepucks::control
