// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli: the headless front end of MORE-pucks.
#include <exception>

#include <fmt/format.h>

#include "morepucks/comm/guardian.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace morepucks;
  CLI::App app{"morepucks-cli: headless MORE-pucks (simulation, tracking, robot links, experiments)", "morepucks-cli"};
  app.set_version_flag("--version", std::string("morepucks-cli ") + MOREPUCKS_VERSION);
  std::string level = "info";
  app.add_option("--log-level", level, "trace, debug, info, warn, error or off")->capture_default_str();
  app.require_subcommand(1, 1);

  cli::CommandList commands;
  cli::addControllersCommand(app, commands);
  cli::addSimulateCommand(app, commands);
  cli::addBenchCommand(app, commands);
  cli::addStudyCommand(app, commands);
#ifdef MOREPUCKS_HAVE_CMD_TRACK
  cli::addTrackCommand(app, commands);
#endif
#ifdef MOREPUCKS_HAVE_CMD_CALIBRATE
  cli::addCalibrateCommand(app, commands);
#endif
#ifdef MOREPUCKS_HAVE_CMD_LINK
  cli::addLinkCommand(app, commands);
#endif
#ifdef MOREPUCKS_HAVE_CMD_EMULATE
  cli::addEmulateCommand(app, commands);
#endif
#ifdef MOREPUCKS_HAVE_CMD_RUN
  cli::addRunCommand(app, commands);
#endif
#ifdef MOREPUCKS_HAVE_CMD_REPLAY
  cli::addReplayCommand(app, commands);
  cli::addCalibrateOdometryCommand(app, commands);
#endif
#ifdef MOREPUCKS_HAVE_CMD_EDIT
  cli::addEditCommand(app, commands);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const cli::Command* chosen = nullptr;
  for (const auto& c : commands) {
    if (c.app->parsed()) {
      chosen = &c;
    }
  }
  if (chosen == nullptr) {
    fmt::print(stderr, "morepucks-cli: no subcommand given (see --help)\n");
    return 2;
  }
  // Commands that open robot ports (link, run, study of experiments) start the guardian process at
  // the first port: if this program is killed, it stops the robots (docs/protocol.md §4.5).
  comm::Guardian::instance().enable();
  try {
    log::setLevel(level);
    cli::installInterruptHandlers();
    const int code = chosen->run();
    comm::Guardian::instance().goodbye();
    log::closeLogFiles();
    return code;
  } catch (const Error& e) {
    comm::Guardian::instance().goodbye();
    log::closeLogFiles();
    fmt::print(stderr, "morepucks-cli {}: error: {}\n", chosen->app->get_name(), e.what());
    return 1;
  } catch (const std::exception& e) {
    comm::Guardian::instance().goodbye();
    log::closeLogFiles();
    fmt::print(stderr, "morepucks-cli {}: internal error: {}\n", chosen->app->get_name(), e.what());
    return 3;
  }
}
