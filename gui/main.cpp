// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks: the Qt GUI. `morepucks --demo` opens the simulated arena with 8 robots running the
// shipped rendezvous experiment; `morepucks --experiment FILE` opens any experiment. Controller
// plugins load first: the folders of File > Plugin folders..., then each --plugins PATH. SIGINT,
// SIGTERM and an exception out of an event handler stop every robot before the process exits; the
// guardian process stops them if it is killed (comm/guardian.hpp).
// (Screenshots and event-loop stall measurements: the morepucks-gui-probe tool, gui/tools/.)
#include <QApplication>
#include <QCommandLineParser>
#include <iostream>

#include "morepucks/comm/guardian.hpp"

#include "exit_guard.hpp"
#include "launch.hpp"

namespace {
/// Says goodbye to the guardian on every way out of main(): the robots were stopped by then.
struct GuardianGoodbye {
  GuardianGoodbye() { morepucks::comm::Guardian::instance().enable(); }
  ~GuardianGoodbye() { morepucks::comm::Guardian::instance().goodbye(); }
  GuardianGoodbye(const GuardianGoodbye&) = delete;
  GuardianGoodbye& operator=(const GuardianGoodbye&) = delete;
};
}  // namespace

int main(int argc, char** argv) {
  const GuardianGoodbye guardian;  // destroyed last: after the window and its runtime
  morepucks::gui::GuardedApplication app(argc, argv);
  const morepucks::gui::SignalExit signal_exit;  // before any robot is connected
  QApplication::setApplicationName("MORE-pucks");
  QApplication::setOrganizationName("morepucks");
  QCommandLineParser parser;
  parser.setApplicationDescription("MORE-pucks: multi-robot experiments with e-pucks");
  parser.addHelpOption();
  const morepucks::gui::Launch launch(parser);
  parser.process(app);
  int exit_code = 0;
  const auto window = launch.open(false, exit_code);
  if (!window) {
    return exit_code;
  }
  try {
    // Returning destroys the window, whose runtime stops every robot, on every way out: the window
    // closed, SIGINT / SIGTERM (130), an exception in an event handler (1).
    return QApplication::exec();
  } catch (const std::exception& e) {
    std::cerr << "morepucks: error: " << e.what() << "\n";
    return 1;
  }
}
