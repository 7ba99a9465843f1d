// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli replay --poses DIR/poses.csv --experiment FILE [--odometry DIR/odometry.csv] [--out DIR]
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "morepucks/app/replay.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

namespace {
struct ReplayArgs {
  std::string poses;
  std::string experiment;
  std::string odometry;
  std::string out;
};
}  // namespace

void addReplayCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("replay", "Re-run the control functions on logged poses, deterministically");
  auto a = std::make_shared<ReplayArgs>();
  sub->add_option("--poses", a->poses, "poses.csv of a run")->required()->check(inputFile());
  sub->add_option("--experiment", a->experiment, "Experiment JSON (the run's experiment.json, or an edited copy)")
      ->required()
      ->check(inputFile());
  sub->add_option("--odometry", a->odometry,
                  "odometry.csv of the run: the step counters the pose estimator re-runs on (default: beside --poses, "
                  "when there)")
      ->check(inputFile());
  sub->add_option("--out", a->out, "Folder for replay-commands.csv and replay-events.csv (default: beside --poses)");
  auto loadPlugins = addPluginsOption(*sub);
  commands.push_back(
      {sub, [a, loadPlugins]() {
         loadPlugins();
         const auto experiment = app::loadExperiment(a->experiment);
         const auto snapshots = app::readPosesCsv(a->poses);
         std::string odometry_file = a->odometry;
         const auto beside = std::filesystem::path(a->poses).parent_path() / "odometry.csv";
         if (odometry_file.empty() && std::filesystem::exists(beside)) {
           odometry_file = beside.string();
         }
         const app::OdometryLog odometry =
             odometry_file.empty() ? app::OdometryLog{} : app::readOdometryCsv(odometry_file);
         const std::string dir = a->out.empty() ? std::filesystem::path(a->poses).parent_path().string() : a->out;
         if (!dir.empty()) {
           std::filesystem::create_directories(dir);
         }
         const auto base = std::filesystem::path(dir.empty() ? "." : dir);
         const auto r = app::replay(experiment, snapshots, (base / "replay-commands.csv").string(),
                                    (base / "replay-events.csv").string(), odometry);
         fmt::print("{} frames, {} control steps, {} gated commands\n", r.frames, r.ticks, r.gated_commands);
         fmt::print("commands: {}\n", (base / "replay-commands.csv").string());
         return 0;
       }});
}

}  // namespace morepucks::cli
