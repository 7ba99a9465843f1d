// SPDX-License-Identifier: GPL-3.0-or-later
// Runs a scenario headless, as fast as possible, and records it in an output folder:
// trajectory.csv, events.csv, diagnostics.csv, metrics.json, scenario.json, trajectory.png and
// log.txt.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "morepucks/sim/scenario.hpp"

namespace morepucks::sim {

struct SimulationOptions {
  std::string out_dir;
  bool progress = true;                          ///< progress bar on stderr
  bool console_log = true;                       ///< the run's log lines also on stderr (log.txt has them all)
  bool plot = true;                              ///< trajectory.png
  bool overwrite = false;                        ///< allow replacing an earlier run's files in out_dir
  const std::atomic<bool>* interrupt = nullptr;  ///< set from a signal handler to stop early
};

struct SimulationMetrics {
  double duration_s = 0.0;  ///< simulated
  std::uint64_t steps = 0;
  std::uint64_t control_steps = 0;
  double wall_time_s = 0.0;
  double real_time_factor = 0.0;
  double min_inter_robot_distance_m = 0.0;
  double min_inter_robot_distance_t_s = 0.0;
  double min_controlled_point_distance_m = 0.0;  ///< ground truth, every physics step
  double initial_spread_m = 0.0;
  double final_spread_m = 0.0;
  std::size_t robots = 0;
  std::size_t halted_robots = 0;
  std::size_t events = 0;
  bool interrupted = false;
  bool stop_condition_met = false;
};

/// @throws IoError when the output cannot be written, Error for a broken scenario.
SimulationMetrics runSimulation(const Scenario& scenario, const SimulationOptions& options);

}  // namespace morepucks::sim
