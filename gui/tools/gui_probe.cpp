// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-gui-probe: the GUI harness for the docs and the benchmarks, not shipped. It opens the
// main window as `morepucks` does (same options) and runs the experiment until stopped, then either
// saves screenshots (--screenshot PNG, repeatable, after --after s and every --every s; the demo
// test and the user guide's pictures) or measures GUI event-loop stalls for S seconds
// (--measure-stalls S, JSON on stdout; docs/benchmarks.md), and quits.
#include <QApplication>
#include <QCommandLineParser>
#include <QElapsedTimer>
#include <QTimer>
#include <iostream>

#include "morepucks/app/latency.hpp"

#include "launch.hpp"

namespace {

using morepucks::gui::MainWindow;

/// Event-loop stall probe: a 5 ms timer; its lateness is how long the GUI thread was busy.
class StallProbe {
 public:
  StallProbe(MainWindow& window, double seconds) {
    clock_.start();
    timer_.setTimerType(Qt::PreciseTimer);
    QObject::connect(&timer_, &QTimer::timeout, [this]() {
      const qint64 now = clock_.nsecsElapsed();
      if (last_ns_ != 0) {
        lateness_.add(std::max<double>(0.0, static_cast<double>(now - last_ns_) / 1e6 - 5.0));
      }
      last_ns_ = now;
    });
    // With robot 1 selected, its odometry preview and every plot run as they would for a user.
    // The Commands plot (a series per robot at the control rate) is the busiest one to show.
    QTimer::singleShot(500, &window, [&window]() {
      window.selectRobot(1);
      window.plots()->setCurrentWidget(window.plots()->chart("commands"));
    });
    QTimer::singleShot(2000, &timer_, [this]() { timer_.start(5); });  // after start-up
    QTimer::singleShot(static_cast<int>((2.0 + seconds) * 1000), &window, [this, &window]() {
      nlohmann::json j;
      j["event_loop_stall"] = lateness_.summary("ms");
      j["frames_shown"] = window.arenaView()->framesShown();
      j["frames_dropped_by_view"] = window.framesDropped();
      j["snapshots_shown"] = window.snapshotsShown();
      j["runtime"] = window.runtime().metrics();
      std::cout << j.dump(2) << "\n";
      QApplication::exit(0);
    });
  }

 private:
  morepucks::app::LatencyStats lateness_;
  QElapsedTimer clock_;
  QTimer timer_;
  qint64 last_ns_ = 0;
};

void scheduleScreenshots(MainWindow& window, const QStringList& files, double first_s, double every_s) {
  QTimer::singleShot(500, &window, [&window]() { window.selectRobot(1); });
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

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName("MORE-pucks");
  QApplication::setOrganizationName("morepucks");
  QCommandLineParser parser;
  parser.setApplicationDescription("MORE-pucks GUI probe: screenshots and event-loop stall measurements");
  parser.addHelpOption();
  const morepucks::gui::Launch launch(parser);
  const QCommandLineOption screenshot(
      "screenshot",
      "Save a PNG of the window after --after seconds, then quit. Repeat the option for a series, one every "
      "--every seconds",
      "PNG");
  const QCommandLineOption after("after", "Seconds before the first --screenshot (default 5)", "S", "5");
  const QCommandLineOption every("every", "Seconds between two --screenshot captures (default 2)", "S", "2");
  const QCommandLineOption stalls("measure-stalls",
                                  "Run the experiment for S seconds while measuring GUI event-loop stalls, print "
                                  "them as JSON and quit",
                                  "S");
  parser.addOptions({screenshot, after, every, stalls});
  parser.process(app);
  if (!parser.isSet(screenshot) && !parser.isSet(stalls)) {
    std::cerr << "morepucks-gui-probe: give --screenshot PNG or --measure-stalls S\n";
    return 2;
  }
  int exit_code = 0;
  const auto window = launch.open(true, exit_code);
  if (!window) {
    return exit_code;
  }
  std::unique_ptr<StallProbe> probe;
  if (parser.isSet(stalls)) {
    probe = std::make_unique<StallProbe>(*window, parser.value(stalls).toDouble());
  }
  if (parser.isSet(screenshot)) {
    scheduleScreenshots(*window, parser.values(screenshot), parser.value(after).toDouble(),
                        parser.value(every).toDouble());
  }
  return QApplication::exec();
}
