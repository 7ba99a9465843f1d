// SPDX-License-Identifier: GPL-3.0-or-later
// Offline replay: re-runs the experiment's pose fusion and control functions on the camera poses and
// step counters a run logged (poses.csv, odometry.csv), through the same PoseFusion and ControlLoop
// (same estimator, tick schedule, channel emulation and safety gate), deterministically. Links are
// taken as healthy throughout, so a replay differs from the run only where a link was down.
#pragma once

#include <istream>
#include <map>
#include <string>
#include <vector>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/app/pose_fusion.hpp"
#include "morepucks/model/snapshot.hpp"

namespace morepucks::app {

/// Reads poses.csv into the camera's snapshots (rows of source camera), one per frame; the
/// estimator's rows (fused, predicted) go to `estimated` when given, one snapshot per frame that
/// has any. Reads the older file without source and pos_std_m too. @throws IoError, ConfigError
/// (with line number)
std::vector<WorldSnapshot> readPosesCsv(const std::string& path, std::vector<WorldSnapshot>* estimated = nullptr);
/// The same from a stream; `path` names the source in messages. @throws ConfigError
std::vector<WorldSnapshot> readPosesCsv(std::istream& in, const std::string& path,
                                        std::vector<WorldSnapshot>* estimated = nullptr);

/// odometry.csv: the counters by the frame at whose processing they were first used.
using OdometryLog = std::map<std::uint64_t, std::vector<OdometrySample>>;
/// @throws IoError, ConfigError (with line number)
OdometryLog readOdometryCsv(const std::string& path);
OdometryLog readOdometryCsv(std::istream& in, const std::string& path);

struct ReplayResult {
  std::size_t frames = 0;
  std::size_t ticks = 0;
  std::size_t gated_commands = 0;
};

/// Replays the camera's `snapshots` (with the counters of `odometry`, for an experiment whose pose
/// source is fused) and writes commands (commands.csv format) to `commands_out`, and events to
/// `events_out` if not empty. @throws IoError
ReplayResult replay(const Experiment& experiment, const std::vector<WorldSnapshot>& snapshots,
                    const std::string& commands_out, const std::string& events_out = {},
                    const OdometryLog& odometry = {});

}  // namespace morepucks::app
