// SPDX-License-Identifier: GPL-3.0-or-later
// Opening the main window from a command line: the options the shipped `morepucks` and the GUI probe
// tool share (--demo, --experiment, --start, --out, --window-size, --plugins), plugin loading, and the
// window.
#pragma once

#include <QCommandLineOption>
#include <QCommandLineParser>
#include <memory>

#include "main_window.hpp"

namespace morepucks::gui {

class Launch {
 public:
  /// Adds the shared options to `parser`.
  explicit Launch(QCommandLineParser& parser);

  /// After parser.process(): loads the saved plugin folders (refusals are warnings) and each
  /// --plugins PATH (refusals are errors), reads the experiment (--experiment, else the demo; run
  /// until stopped when `until_stopped` or --demo), opens the window at --window-size and shows it,
  /// and with --demo or --start starts it. nullptr after printing the error; `exit_code` then says which (1: an
  /// error, 2: a bad --window-size).
  std::unique_ptr<MainWindow> open(bool until_stopped, int& exit_code) const;
  bool demo() const { return parser_.isSet(demo_); }

 private:
  bool loadPlugins() const;
  QCommandLineParser& parser_;
  QCommandLineOption demo_;
  QCommandLineOption experiment_;
  QCommandLineOption start_;
  QCommandLineOption out_;
  QCommandLineOption size_;
  QCommandLineOption plugins_;
};

}  // namespace morepucks::gui
