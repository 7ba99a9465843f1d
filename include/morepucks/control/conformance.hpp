// SPDX-License-Identifier: GPL-3.0-or-later
// The controller conformance suite: what every registered control function, built in or loaded
// from a plugin, must satisfy. Run by tests/controllers and `morepucks-cli controllers --check`.
#pragma once

#include <string>
#include <vector>

namespace morepucks::control {

class ControllerRegistry;

/// Runs the controller `name` with its default parameters on random worlds (1 to 12 robots, every
/// model that accepts its output kind): each command must be of the declared kind, finite and
/// bounded, within the message limits, deterministic (two instances agree), and create/reset/step
/// must not throw. Returns one line per problem found (empty: it conforms). @throws Error (unknown name)
std::vector<std::string> checkBehaviour(const std::string& name, const ControllerRegistry& registry);

/// Checks that the declaration refuses an unknown parameter, a real beyond its maximum and a text
/// given for a real. Returns one line per problem (empty: it conforms). @throws Error (unknown name)
std::vector<std::string> checkParameterChecks(const std::string& name, const ControllerRegistry& registry);

/// Both checks.
std::vector<std::string> checkConformance(const std::string& name, const ControllerRegistry& registry);

}  // namespace morepucks::control
