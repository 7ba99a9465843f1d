// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli simulate [--scenario FILE] [--out DIR] [--seed N] [--duration S]
// FILE is a scenario or an experiment (app::loadRun tells them apart by their content).
// Without --scenario the embedded default (config/scenarios/rendezvous.json) runs; without --out a
// fresh folder runs/simulate-<name>-<date>-<time> is created.
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "morepucks/app/run_description.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/sim/sim_runner.hpp"

#include "cli_common.hpp"
#include "commands.hpp"
#include "embedded_scenario.hpp"

namespace morepucks::cli {

namespace {
struct SimulateArgs {
  std::string scenario;
  std::string out;
  std::optional<std::uint64_t> seed;
  std::optional<double> duration_s;
  bool force = false;
  bool no_progress = false;
  bool no_plot = false;
  std::size_t threads = 0;
};
}  // namespace

void addSimulateCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("simulate", "Run a scenario in the built-in simulator, as fast as possible");
  auto a = std::make_shared<SimulateArgs>();
  sub->add_option("--scenario", a->scenario,
                  "Scenario JSON, or an experiment whose robots then run in the simulator (default: the embedded "
                  "8-robot rendezvous)")
      ->check(inputFile());
  sub->add_option("--out", a->out, "Output folder (default: a new runs/simulate-<name>-<time>)");
  sub->add_option("--seed", a->seed, "Seed for starts and noise (overrides the scenario's)");
  sub->add_option("--duration", a->duration_s, "Simulated seconds (overrides the scenario's)")
      ->check(CLI::Range(1e-3, 86400.0));
  sub->add_flag("--force", a->force, "Replace the files of an earlier run in --out");
  sub->add_flag("--no-progress", a->no_progress, "No progress bar");
  sub->add_flag("--no-plot", a->no_plot, "Do not render trajectory.png");
  sub->add_option("--threads", a->threads, "Cores to use (0: all; the results do not depend on it)")
      ->capture_default_str();
  sub->footer(
      "Writes trajectory.csv (t,robot,x_m,y_m,theta_rad,...), events.csv, metrics.json, scenario.json,\n"
      "trajectory.png and log.txt into the output folder.");
  auto loadPlugins = addPluginsOption(*sub);
  commands.push_back(
      {sub, [a, loadPlugins]() {
         loadPlugins();
         std::string note;  // what of an experiment the simulator does not use
         sim::Scenario scenario = a->scenario.empty() ? sim::parseScenario(kEmbeddedRendezvousScenario,
                                                                           "<embedded rendezvous.json>", a->seed)
                                                      : app::asScenario(app::loadRun(a->scenario, a->seed), &note);
         if (!note.empty()) {
           log::logger()->info("note: {}", note);
         }
         if (a->duration_s) {
           scenario.duration_s = *a->duration_s;
         }
         sim::SimulationOptions options;
         options.out_dir = a->out.empty() ? log::createUniqueRunDir("runs", "simulate-" + scenario.name) : a->out;
         options.progress = !a->no_progress;
         options.plot = !a->no_plot;
         options.overwrite = a->force;
         options.interrupt = &interruptRequested();
         options.threads = a->threads;
         const log::RunMetrics run = sim::runSimulation(scenario, options);
         const log::SimulatorMetrics& m = *run.simulator;
         fmt::print(
             "{} robots, {:.1f} s simulated in {:.2f} s ({:.{}f}x real time); final spread {:.3f} m, "
             "closest approach {:.3f} m{}\n",
             m.robots, run.duration_s, m.wall_time_s, m.real_time_factor, m.real_time_factor < 10.0 ? 2 : 0,
             m.final_spread_m, m.min_inter_robot_distance_m, m.stop_condition_met ? " (stop condition met)" : "");
         if (m.halted_robots > 0) {
           fmt::print("{} robot(s) were stopped by the framework; see events.csv\n", m.halted_robots);
         }
         fmt::print("logs:       {}/{}, {}, {}, log.txt\n", options.out_dir,
                    log::logFileName("trajectory.csv", scenario.log_format),
                    log::logFileName("diagnostics.csv", scenario.log_format),
                    log::logFileName("events.csv", scenario.log_format));
         fmt::print("metrics:    {}/metrics.json\n", options.out_dir);
         if (options.plot) {
           fmt::print("plot:       {}/trajectory.png\n", options.out_dir);
         }
         return m.interrupted ? 130 : 0;
       }});
}

}  // namespace morepucks::cli
