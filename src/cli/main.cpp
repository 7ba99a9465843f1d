// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli: the headless front end of MORE-pucks.
#include <cstdio>
#include <exception>
#include <string>

#include <fmt/format.h>

#include "morepucks/comm/guardian.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace {

/// The subcommand of `at` called `word`, or nullptr.
const CLI::App* subcommandNamed(const CLI::App* at, const std::string& word) {
  for (const CLI::App* s : at->get_subcommands([](const CLI::App*) { return true; })) {
    if (s->get_name() == word) {
      return s;
    }
  }
  return nullptr;
}

/// "morepucks-cli" and the subcommands named on the command line ("morepucks-cli study merge"), for
/// messages about a command line that did not parse.
std::string invokedName(const CLI::App& app, int argc, char** argv) {
  std::string name = "morepucks-cli";
  const CLI::App* at = &app;
  for (int i = 1; i < argc; ++i) {
    if (const CLI::App* sub = subcommandNamed(at, argv[i])) {
      name += " " + sub->get_name();
      at = sub;
    }
  }
  return name;
}

/// The first word of the command line that is neither a known option nor a subcommand of the
/// commands named before it ("--tyop", "no-such-command"), if any: CLI11 reports a missing required
/// option before an unknown one, and "a subcommand is required" for a mistyped command.
std::string firstUnknown(const CLI::App& app, int argc, char** argv) {
  const CLI::App* at = &app;
  bool option_value = false;  // the word after an option that takes a value
  for (int i = 1; i < argc; ++i) {
    std::string word = argv[i];
    if (option_value && word.rfind("--", 0) != 0) {
      option_value = false;  // (a value, maybe negative; the values of multi-value options are not told apart)
      continue;
    }
    if (word.rfind("--", 0) == 0 || (word.size() == 2 && word[0] == '-')) {
      std::string name = word.substr(0, word.find('='));
      const CLI::Option* o = nullptr;
      for (const CLI::App* a = at; a != nullptr && o == nullptr; a = a->get_parent()) {
        o = a->get_option_no_throw(name);
      }
      if (o == nullptr) {
        return name;
      }
      option_value = o->get_type_size() != 0 && word.find('=') == std::string::npos;
      continue;
    }
    if (const CLI::App* sub = subcommandNamed(at, word)) {
      at = sub;
    } else if (at->get_subcommands([](const CLI::App*) { return true; }).size() > 0 &&
               at->get_require_subcommand_min() > 0) {
      return word;  // where a command is required, a word that names none
    }
  }
  return {};
}

/// A message on one line: line breaks become "; ".
std::string oneLine(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) {
    text.pop_back();
  }
  std::string out;
  for (const char c : text) {
    if (c == '\n') {
      out += "; ";
    } else if (c != '\r') {
      out += c;
    }
  }
  return out;
}

/// The program: the commands set up, parsed and run (main only adds the last catch).
int runCli(int argc, char** argv) {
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

  // The one exit-code contract (cli_common.hpp, README "Exit codes"): CLI11's own codes are mapped
  // to kExitUsage; an input file that is missing or unreadable is bad input, kExitFailed.
  const std::string name = invokedName(app, argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      return app.exit(e);  // --help, --help-all, --version
    }
    const std::string unknown = firstUnknown(app, argc, argv);
    const std::string what = unknown.empty()              ? oneLine(e.what())
                             : unknown.rfind('-', 0) == 0 ? "unknown option " + unknown
                                                          : "unknown command " + unknown;
    fmt::print(stderr, "{}: usage error: {} (see {} --help)\n", name, what, name);
    return cli::kExitUsage;
  } catch (const Error& e) {
    fmt::print(stderr, "{}: error: {}\n", name, oneLine(e.what()));
    return cli::kExitFailed;
  }
  const cli::Command* chosen = nullptr;
  for (const auto& c : commands) {
    if (c.app->parsed()) {
      chosen = &c;
    }
  }
  if (chosen == nullptr) {
    fmt::print(stderr, "morepucks-cli: usage error: no subcommand given (see morepucks-cli --help)\n");
    return cli::kExitUsage;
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
    fmt::print(stderr, "{}: error: {}\n", name, oneLine(e.what()));
    return cli::kExitFailed;
  } catch (const std::exception& e) {
    comm::Guardian::instance().goodbye();
    log::closeLogFiles();
    fmt::print(stderr, "{}: internal error (a bug: please report it with this line and the command): {}\n", name,
               oneLine(e.what()));
    return cli::kExitInternal;
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return runCli(argc, argv);
  } catch (...) {  // only setting the commands up can get here: a bug
    std::fputs("morepucks-cli: internal error while setting up the commands (a bug: please report it)\n", stderr);
    return morepucks::cli::kExitInternal;
  }
}
