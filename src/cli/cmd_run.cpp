// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli run --experiment FILE --out DIR [--duration S]
// FILE is an experiment or a scenario (run on the simulated arena; app::loadRun tells them apart).
#include <filesystem>
#include <memory>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "morepucks/app/run_description.hpp"
#include "morepucks/app/runtime.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/log/progress.hpp"
#include "morepucks/model/error.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

namespace {
struct RunArgs {
  std::string experiment;
  std::string out;
  std::optional<double> duration_s;
  bool no_progress = false;
};
}  // namespace

void addRunCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("run", "Run a closed-loop experiment (camera or simulated arena) headless");
  auto a = std::make_shared<RunArgs>();
  sub->add_option("--experiment", a->experiment,
                  "Experiment JSON (config/experiments/*.json), or a scenario to run on the simulated arena")
      ->required()
      ->check(inputFile());
  sub->add_option("--out", a->out, "Output folder (default: a new runs/<name>-<time>); never overwritten");
  sub->add_option("--duration", a->duration_s, "Seconds to run (overrides the experiment's; 0 = until Ctrl-C)")
      ->check(CLI::Range(0.0, 86400.0));
  sub->add_flag("--no-progress", a->no_progress, "No progress bar");
  sub->footer(
      "Writes poses.csv, odometry.csv, commands.csv, events.csv, truth.csv (simulated), experiment.json,\n"
      "metrics.json, log.txt and optionally video.avi. SIGINT/SIGTERM stop every robot and end the run cleanly.");
  auto loadPlugins = addPluginsOption(*sub);
  commands.push_back(
      {sub, [a, loadPlugins]() {
         loadPlugins();
         std::string note;  // what of a scenario the simulated arena does not use
         app::Experiment e = app::asExperiment(app::loadRun(a->experiment), &note);
         if (!note.empty()) {
           log::logger()->info("note: {}", note);
         }
         if (a->duration_s) {
           e.duration_s = *a->duration_s;
         }
         const std::string out = a->out.empty() ? log::createUniqueRunDir("runs", e.name) : a->out;
         log::prepareOutputDir(out, "poses.csv", false);  // a second run never overwrites the first
         log::addLogFile((std::filesystem::path(out) / "log.txt").string());
         app::Runtime runtime(e, out);
         runtime.start();
         log::ProgressBar bar(fmt::format("run {}", e.name));
         while (!runtime.finished() && !interruptRequested().load()) {
           std::this_thread::sleep_for(std::chrono::milliseconds(50));
           if (!a->no_progress && e.duration_s > 0) {
             bar.update(runtime.elapsedSeconds() / e.duration_s,
                        fmt::format("t={:.1f}s stops={}", runtime.elapsedSeconds(), runtime.safetyStops()));
           }
         }
         const bool interrupted = interruptRequested().load();
         runtime.stop();
         if (!a->no_progress) {
           bar.finish(fmt::format("t={:.1f}s", runtime.elapsedSeconds()));
         }
         const auto m = runtime.metrics();
         fmt::print("{:.1f} s, {} frames ({} dropped), {} control steps, {} safety stops\n", m.value("duration_s", 0.0),
                    m.value("frames_captured", 0), m.value("dropped_frames", 0), m.value("control_steps", 0),
                    m.value("safety_stops", 0));
         fmt::print("capture -> command written: p50 {:.2f} ms, p99 {:.2f} ms\n",
                    m["latency"]["capture_to_written"].value("p50_ms", 0.0),
                    m["latency"]["capture_to_written"].value("p99_ms", 0.0));
         if (m.contains("tracking_vs_truth")) {
           fmt::print("tracking vs truth: median {:.2f} mm, p99 {:.2f} mm\n",
                      m["tracking_vs_truth"]["position_error"].value("p50_mm", 0.0),
                      m["tracking_vs_truth"]["position_error"].value("p99_mm", 0.0));
         }
         // What each robot confirmed of its stop (exit 4 when one could not confirm: it may still move).
         bool all_confirmed = true;
         for (const auto& [id, r] : runtime.stopReports()) {
           all_confirmed = all_confirmed && r.confirmed;
           fmt::print("robot {}: {}\n", id.value,
                      r.confirmed ? fmt::format("stopped (confirmed at t = {:.3f} s)", toSeconds(r.at))
                                  : app::unconfirmedText(r));
         }
         fmt::print("logs: {}/ (poses.csv, odometry.csv, commands.csv, events.csv, metrics.json, log.txt)\n", out);
         if (!all_confirmed) {
           if (const std::string failure = runtime.failure(); !failure.empty()) {
             fmt::print(stderr, "morepucks-cli run: experiment \"{}\" ended early: {}\n", e.name, failure);
           }
           fmt::print(stderr,
                      "morepucks-cli run: a robot did not confirm its stop: it may still be moving (the guardian "
                      "process goes on stopping it)\n");
           return kExitUnconfirmed;
         }
         if (const std::string failure = runtime.failure(); !failure.empty()) {
           throw IoError(fmt::format("experiment \"{}\" ended early: {}; every robot was stopped; logs in {}", e.name,
                                     failure, out));
         }
         return interrupted ? 130 : 0;
       }});
}

}  // namespace morepucks::cli
