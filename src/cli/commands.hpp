// SPDX-License-Identifier: GPL-3.0-or-later
// Subcommands of morepucks-cli. Each add*Command() creates its CLI11 subcommand and the action run
// when it is chosen. Actions return the process exit code; they throw morepucks::Error on bad input
// (main prints one clear line and exits 1).
#pragma once

#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

namespace morepucks::cli {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using CommandList = std::vector<Command>;

void addControllersCommand(CLI::App& app, CommandList& commands);
void addSimulateCommand(CLI::App& app, CommandList& commands);
void addBenchCommand(CLI::App& app, CommandList& commands);
void addStudyCommand(CLI::App& app, CommandList& commands);
// Added by the vision, communication and runtime layers (compiled when their files exist):
void addTrackCommand(CLI::App& app, CommandList& commands);
void addCalibrateCommand(CLI::App& app, CommandList& commands);
void addCalibrateOdometryCommand(CLI::App& app, CommandList& commands);
void addLinkCommand(CLI::App& app, CommandList& commands);
void addEmulateCommand(CLI::App& app, CommandList& commands);
void addRunCommand(CLI::App& app, CommandList& commands);
void addReplayCommand(CLI::App& app, CommandList& commands);
void addEditCommand(CLI::App& app, CommandList& commands);

}  // namespace morepucks::cli
