// SPDX-License-Identifier: GPL-3.0-or-later
// Runs a scenario headless, as fast as possible, and records it in an output folder:
// trajectory.csv, events.csv, diagnostics.csv, metrics.json, scenario.json, trajectory.png and
// log.txt.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "morepucks/log/run_metrics.hpp"
#include "morepucks/sim/scenario.hpp"

namespace morepucks::sim {

struct SimulationOptions {
  std::string out_dir;
  bool progress = true;                          ///< progress bar on stderr
  bool console_log = true;                       ///< the run's log lines also on stderr (log.txt has them all)
  bool plot = true;                              ///< trajectory.png
  bool overwrite = false;                        ///< allow replacing an earlier run's files in out_dir
  const std::atomic<bool>* interrupt = nullptr;  ///< set from a signal handler to stop early
  std::size_t threads = 1;                       ///< cores to use (0: all); results do not depend on it
};

/// Its metrics (the simulator part set). @throws IoError when the output cannot be written, Error for a broken
/// scenario.
log::RunMetrics runSimulation(const Scenario& scenario, const SimulationOptions& options);

}  // namespace morepucks::sim
