// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

namespace morepucks::gui {

/// The shipped config/ folder: in the working directory, the install prefix (share/morepucks/config),
/// next to the build tree, or the source tree it was built from.
std::string configDir();
/// config/experiments/sim-rendezvous.json, the demo experiment.
std::string demoExperiment();

}  // namespace morepucks::gui
