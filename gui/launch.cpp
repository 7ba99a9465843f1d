// SPDX-License-Identifier: GPL-3.0-or-later
// Launch: the shared command-line options, plugin loading and opening the main window.
#include "launch.hpp"

#include <QMessageBox>
#include <QTimer>
#include <iostream>

#include "morepucks/app/experiment.hpp"

#include "config_paths.hpp"
#include "plugin_settings.hpp"

namespace morepucks::gui {

Launch::Launch(QCommandLineParser& parser)
    : parser_(parser),
      demo_("demo", "Open the simulated arena with 8 robots running the shipped rendezvous"),
      experiment_("experiment", "Experiment file to open", "FILE"),
      start_("start", "Start the experiment as soon as the window is open"),
      out_("out", "Output folder for the run's records (default: a new runs/<name>-<time>)", "DIR"),
      size_("window-size", "Window size in pixels, e.g. 1600x1200 (screenshots for the docs)", "WxH"),
      plugins_("plugins", "Load controller plugins: a .so file or a folder of them; repeatable", "PATH") {
  parser.addOptions({demo_, experiment_, start_, out_, size_, plugins_});
}

bool Launch::loadPlugins() const {
  // A saved folder that no longer loads must not lock the GUI out: warn and go on.
  if (const QStringList refusals = loadPluginPaths(pluginFolders()); !refusals.isEmpty()) {
    std::cerr << "morepucks: warning: " << refusals.join("\nmorepucks: warning: ").toStdString() << "\n";
    QMessageBox::warning(nullptr, "Plugin folders", refusals.join('\n'));
  }
  if (const QStringList refusals = loadPluginPaths(parser_.values(plugins_)); !refusals.isEmpty()) {
    std::cerr << "morepucks: error: " << refusals.join("\nmorepucks: error: ").toStdString() << "\n";
    return false;
  }
  return true;
}

std::unique_ptr<MainWindow> Launch::open(bool until_stopped, int& exit_code) const {
  exit_code = 1;
  if (!loadPlugins()) {
    return nullptr;
  }
  std::string path = parser_.value(experiment_).toStdString();
  if (path.empty()) {
    path = demoExperiment();
    if (!demo()) {
      std::cerr << "morepucks: no --experiment given; opening the demo (" << path << ")\n";
    }
  }
  std::unique_ptr<MainWindow> window;
  try {
    auto e = app::loadExperiment(path);
    if (demo() || until_stopped) {
      e.duration_s = 0;
    }
    window = std::make_unique<MainWindow>(e, parser_.value(out_).toStdString());
  } catch (const std::exception& e) {
    std::cerr << "morepucks: error: " << e.what() << "\n";
    return nullptr;
  }
  if (parser_.isSet(size_)) {
    const QStringList wh = parser_.value(size_).split('x');
    if (wh.size() != 2 || wh[0].toInt() < 320 || wh[1].toInt() < 240) {
      std::cerr << "morepucks: --window-size expects WxH (at least 320x240), got " << parser_.value(size_).toStdString()
                << "\n";
      exit_code = 2;
      return nullptr;
    }
    window->resize(wh[0].toInt(), wh[1].toInt());
  }
  window->show();
  if (demo() || until_stopped || parser_.isSet(start_)) {
    QTimer::singleShot(0, window.get(), &MainWindow::startExperiment);
  }
  exit_code = 0;
  return window;
}

}  // namespace morepucks::gui
