// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks: the Qt GUI. `morepucks --demo` opens the simulated arena with 8 robots running the
// shipped rendezvous experiment; `morepucks --experiment FILE` opens any experiment. Controller
// plugins load first: the folders of File > Plugin folders..., then each --plugins PATH. SIGINT,
// SIGTERM and an exception out of an event handler stop every robot before the process exits.
#include <QApplication>
#include <QCommandLineParser>
#include <QElapsedTimer>
#include <QMessageBox>
#include <QTimer>
#include <iostream>

#include "morepucks/app/experiment.hpp"
#include "morepucks/app/latency.hpp"

#include "config_paths.hpp"
#include "exit_guard.hpp"
#include "main_window.hpp"
#include "plugin_settings.hpp"

int main(int argc, char** argv) {
  morepucks::gui::GuardedApplication app(argc, argv);
  const morepucks::gui::SignalExit signal_exit;  // before any robot is connected
  QApplication::setApplicationName("MORE-pucks");
  QApplication::setOrganizationName("morepucks");
  QCommandLineParser parser;
  parser.setApplicationDescription("MORE-pucks: multi-robot experiments with e-pucks");
  parser.addHelpOption();
  QCommandLineOption demo("demo", "Open the simulated arena with 8 robots running the shipped rendezvous");
  QCommandLineOption experiment("experiment", "Experiment file to open", "FILE");
  QCommandLineOption start("start", "Start the experiment as soon as the window is open");
  QCommandLineOption out("out", "Output folder for the run's records (default: a new runs/<name>-<time>)", "DIR");
  QCommandLineOption screenshot("screenshot",
                                "Save a PNG of the window after --after seconds, then quit. Repeat the option for "
                                "a series, one every --every seconds",
                                "PNG");
  QCommandLineOption after("after", "Seconds before the first --screenshot (default 5)", "S", "5");
  QCommandLineOption every("every", "Seconds between two --screenshot captures (default 2)", "S", "2");
  QCommandLineOption stalls("measure-stalls",
                            "Run the experiment for S seconds while measuring GUI event-loop stalls, print them "
                            "as JSON and quit",
                            "S");
  QCommandLineOption size("window-size", "Window size in pixels, e.g. 1600x1200 (screenshots for the docs)", "WxH");
  QCommandLineOption plugins("plugins", "Load controller plugins: a .so file or a folder of them; repeatable", "PATH");
  parser.addOptions({demo, experiment, start, out, screenshot, after, every, stalls, size, plugins});
  parser.process(app);

  // A saved folder that no longer loads must not lock the GUI out: warn and go on.
  if (const QStringList refusals = morepucks::gui::loadPluginPaths(morepucks::gui::pluginFolders());
      !refusals.isEmpty()) {
    std::cerr << "morepucks: warning: " << refusals.join("\nmorepucks: warning: ").toStdString() << "\n";
    QMessageBox::warning(nullptr, "Plugin folders", refusals.join('\n'));
  }
  if (const QStringList refusals = morepucks::gui::loadPluginPaths(parser.values(plugins)); !refusals.isEmpty()) {
    std::cerr << "morepucks: error: " << refusals.join("\nmorepucks: error: ").toStdString() << "\n";
    return 1;
  }

  std::string path = parser.value(experiment).toStdString();
  if (path.empty()) {
    path = morepucks::gui::demoExperiment();
    if (!parser.isSet(demo)) {
      std::cerr << "morepucks: no --experiment given; opening the demo (" << path << ")\n";
    }
  }
  try {
    auto e = morepucks::app::loadExperiment(path);
    if (parser.isSet(demo) || parser.isSet(screenshot) || parser.isSet(stalls)) {
      e.duration_s = 0;
    }
    morepucks::gui::MainWindow window(e, parser.value(out).toStdString());
    if (parser.isSet(size)) {
      const QStringList wh = parser.value(size).split('x');
      if (wh.size() != 2 || wh[0].toInt() < 320 || wh[1].toInt() < 240) {
        std::cerr << "morepucks: --window-size expects WxH (at least 320x240), got " << parser.value(size).toStdString()
                  << "\n";
        return 2;
      }
      window.resize(wh[0].toInt(), wh[1].toInt());
    }
    window.show();
    if (parser.isSet(demo) || parser.isSet(start) || parser.isSet(screenshot) || parser.isSet(stalls)) {
      QTimer::singleShot(0, &window, &morepucks::gui::MainWindow::startExperiment);
    }
    // Event-loop stall probe: a 5 ms timer; its lateness is how long the GUI thread was busy.
    morepucks::app::LatencyStats lateness;
    QElapsedTimer clock;
    QTimer probe;
    qint64 last_ns = 0;
    if (parser.isSet(stalls)) {
      clock.start();
      probe.setTimerType(Qt::PreciseTimer);
      QObject::connect(&probe, &QTimer::timeout, [&]() {
        const qint64 now = clock.nsecsElapsed();
        if (last_ns != 0) {
          lateness.add(std::max<double>(0.0, (now - last_ns) / 1e6 - 5.0));
        }
        last_ns = now;
      });
      // With robot 1 selected, its odometry preview and every plot run as they would for a user.
      // The Commands plot (a series per robot at the control rate) is the busiest one to show.
      QTimer::singleShot(500, &window, [&window]() {
        window.selectRobot(1);
        window.plots()->setCurrentWidget(window.plots()->chart("commands"));
      });
      QTimer::singleShot(2000, [&]() { probe.start(5); });  // after start-up
      QTimer::singleShot(static_cast<int>((2.0 + parser.value(stalls).toDouble()) * 1000), [&]() {
        nlohmann::json j;
        j["event_loop_stall"] = lateness.summary("ms");
        j["frames_shown"] = window.arenaView()->framesShown();
        j["frames_dropped_by_view"] = window.framesDropped();
        j["snapshots_shown"] = window.snapshotsShown();
        j["runtime"] = window.runtime().metrics();
        std::cout << j.dump(2) << "\n";
        QApplication::exit(0);
      });
    }
    if (parser.isSet(screenshot)) {
      QTimer::singleShot(500, &window, [&window]() { window.selectRobot(1); });
      const QStringList files = parser.values(screenshot);
      const double first_s = parser.value(after).toDouble();
      const double every_s = parser.value(every).toDouble();
      for (int i = 0; i < files.size(); ++i) {
        const QString file = files[i];
        const bool last = i + 1 == files.size();
        QTimer::singleShot(static_cast<int>((first_s + i * every_s) * 1000), &window, [&window, file, last]() {
          const bool ok = window.grab().save(file);
          std::cout << (ok ? "screenshot: " : "cannot write ") << file.toStdString() << std::endl;
          if (!ok || last) {
            QApplication::exit(ok ? 0 : 1);
          }
        });
      }
    }
    // Leaving this scope destroys the window, whose runtime stops every robot, on every way out:
    // the window closed, the last screenshot, SIGINT / SIGTERM (130), an exception in a handler (1).
    return QApplication::exec();
  } catch (const std::exception& e) {
    std::cerr << "morepucks: error: " << e.what() << "\n";
    return 1;
  }
}
