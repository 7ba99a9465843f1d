// SPDX-License-Identifier: GPL-3.0-or-later
// One description of a run for both runners. A scenario (the simulator's file) and an experiment
// (the arena's: a scenario's core plus the hardware — source, vision, ports, widgets, recording)
// are told apart by their content and read by their one reader; either is then seen as the other:
// an experiment's robots run in the simulator, a scenario runs on the simulated arena.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/app/experiment.hpp"
#include "morepucks/sim/scenario.hpp"

namespace morepucks::app {

enum class RunKind { scenario, experiment };
const char* toString(RunKind kind);

/// An experiment names its "source" or its "vision"; a scenario has neither.
RunKind runKindOf(const nlohmann::json& document);

/// A run description as read: its kind and the typed form of that kind.
struct RunDescription {
  RunKind kind = RunKind::scenario;
  std::optional<sim::Scenario> scenario;  ///< kind == scenario
  std::optional<Experiment> experiment;   ///< kind == experiment
  const std::string& name() const;
};

/// Reads `document` (from `path`; relative paths resolve next to it) as what it is. `seed` replaces
/// the scenario's "seed" or the experiment's "simulation.seed". @throws ConfigError
RunDescription parseRun(const nlohmann::json& document, const std::string& path,
                        std::optional<std::uint64_t> seed = std::nullopt);
/// @throws ConfigError naming the file (unreadable, not JSON, or what parseRun refuses).
RunDescription loadRun(const std::string& path, std::optional<std::uint64_t> seed = std::nullopt);

/// The run as the simulator runs it: a scenario as it is; an experiment's robots, arena, geometry,
/// channel, control rate, duration, seed and success criterion (its source, vision, ports, widgets,
/// recording and arena safety settings are not used: `note`, when given, gets one line saying so).
/// @throws ConfigError naming the robot without an "initial_pose", or an experiment without a duration.
sim::Scenario asScenario(const RunDescription& run, std::string* note = nullptr);

/// The run on the simulated arena: an experiment as it is; a scenario's robots as emulated e-pucks
/// wearing the simulated camera's marker colours (config/arenas/sim-arena-640.json), in the
/// scenario's arena, with its control period, duration, seed, channel, geometry and success.
/// What the arena has of its own (its camera noise, its collisions) replaces the scenario's noise,
/// proximity, collisions, stop condition and physics step: `note` gets one line naming those given.
/// @throws ConfigError naming the robot when the arena cannot show it (a model other than the
/// e-puck, more robots than marker colours, an active window).
Experiment asExperiment(const RunDescription& run, std::string* note = nullptr);

}  // namespace morepucks::app
