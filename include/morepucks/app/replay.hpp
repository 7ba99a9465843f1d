// SPDX-License-Identifier: GPL-3.0-or-later
// Offline replay: re-runs the experiment's control functions on the poses a run logged, through the
// same ControlLoop (same tick schedule, channel emulation and safety gate), deterministically. Links
// are taken as healthy throughout, so a replay differs from the run only where a link was down.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/model/snapshot.hpp"

namespace morepucks::app {

/// Reads poses.csv into snapshots, one per frame. @throws IoError, ConfigError (with line number)
std::vector<WorldSnapshot> readPosesCsv(const std::string& path);
/// The same from a stream; `path` names the source in messages. @throws ConfigError
std::vector<WorldSnapshot> readPosesCsv(std::istream& in, const std::string& path);

struct ReplayResult {
  std::size_t frames = 0;
  std::size_t ticks = 0;
  std::size_t gated_commands = 0;
};

/// Replays `snapshots` and writes commands (commands.csv format) to `commands_out`, and events to
/// `events_out` if not empty. @throws IoError
ReplayResult replay(const Experiment& experiment, const std::vector<WorldSnapshot>& snapshots,
                    const std::string& commands_out, const std::string& events_out = {});

}  // namespace morepucks::app
