// SPDX-License-Identifier: GPL-3.0-or-later
// One study run of an experiment on the simulated arena: emulated e-pucks on pseudo-terminals, the
// rendered camera, the real tracker, links and safety gate, in real time (private to the study).
#pragma once

#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/app/run_description.hpp"

namespace morepucks::study {

/// The run on the simulated arena (app::asExperiment: an experiment, or a scenario the arena can
/// show). @throws ConfigError; InvalidArgument when it does not use the simulated arena or has no duration
app::Experiment studyExperiment(const app::RunDescription& run);

/// Runs the experiment for its duration into `run_dir` and returns its metrics.json document;
/// `interrupted` is set when `interrupt` cut it short. @throws what the runtime throws
nlohmann::json runExperiment(const app::Experiment& experiment, const std::string& run_dir,
                             const std::atomic<bool>* interrupt, bool& interrupted);

}  // namespace morepucks::study
