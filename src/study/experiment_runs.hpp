// SPDX-License-Identifier: GPL-3.0-or-later
// One study run of an experiment on the simulated arena: emulated e-pucks on pseudo-terminals, the
// rendered camera, the real tracker, links and safety gate, in real time (private to the study).
#pragma once

#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/app/experiment.hpp"

namespace morepucks::study {

/// The experiment of `doc` (read from `path`, relative paths resolved next to it) with `seed` as
/// its simulation seed. @throws ConfigError; InvalidArgument when it does not use the simulated arena
app::Experiment studyExperiment(const nlohmann::json& doc, const std::string& path, std::uint64_t seed);

/// Runs the experiment for its duration into `run_dir` and returns its metrics.json document;
/// `interrupted` is set when `interrupt` cut it short. @throws what the runtime throws
nlohmann::json runExperiment(const app::Experiment& experiment, const std::string& run_dir,
                             const std::atomic<bool>* interrupt, bool& interrupted);

}  // namespace morepucks::study
