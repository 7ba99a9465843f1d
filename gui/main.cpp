// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks: the Qt GUI. `morepucks --demo` opens the simulated arena with 8 robots running the
// shipped rendezvous experiment; `morepucks --experiment FILE` opens any experiment.
#include <QApplication>
#include <QCommandLineParser>
#include <QMessageBox>
#include <QTimer>
#include <iostream>

#include "morepucks/app/experiment.hpp"

#include "config_paths.hpp"
#include "main_window.hpp"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("MORE-pucks");
  QApplication::setOrganizationName("morepucks");
  QCommandLineParser parser;
  parser.setApplicationDescription("MORE-pucks: multi-robot experiments with e-pucks");
  parser.addHelpOption();
  QCommandLineOption demo("demo", "Open the simulated arena with 8 robots running the shipped rendezvous");
  QCommandLineOption experiment("experiment", "Experiment file to open", "FILE");
  QCommandLineOption out("out", "Output folder for the run's records (default: a new runs/<name>-<time>)", "DIR");
  QCommandLineOption screenshot("screenshot", "Save a PNG of the window after --after seconds, then quit", "PNG");
  QCommandLineOption after("after", "Seconds before --screenshot (default 5)", "S", "5");
  parser.addOptions({demo, experiment, out, screenshot, after});
  parser.process(app);

  std::string path = parser.value(experiment).toStdString();
  if (path.empty()) {
    path = morepucks::gui::demoExperiment();
    if (!parser.isSet(demo)) {
      std::cerr << "morepucks: no --experiment given; opening the demo (" << path << ")\n";
    }
  }
  try {
    auto e = morepucks::app::loadExperiment(path);
    if (parser.isSet(demo) || parser.isSet(screenshot)) {
      e.duration_s = 0;
    }
    morepucks::gui::MainWindow window(e, parser.value(out).toStdString());
    window.show();
    if (parser.isSet(demo) || parser.isSet(screenshot)) {
      QTimer::singleShot(0, &window, &morepucks::gui::MainWindow::startExperiment);
    }
    if (parser.isSet(screenshot)) {
      QTimer::singleShot(500, &window, [&window]() { window.selectRobot(1); });
      const QString file = parser.value(screenshot);
      QTimer::singleShot(static_cast<int>(parser.value(after).toDouble() * 1000), &window, [&window, file]() {
        const bool ok = window.grab().save(file);
        std::cout << (ok ? "screenshot: " : "cannot write ") << file.toStdString() << "\n";
        QApplication::exit(ok ? 0 : 1);
      });
    }
    return QApplication::exec();
  } catch (const std::exception& e) {
    std::cerr << "morepucks: error: " << e.what() << "\n";
    return 1;
  }
}
