// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-gui-probe: the GUI harness for the docs and the benchmarks, not shipped. It opens the
// main window as `morepucks` does (same options) and runs the experiment until stopped, then either
// saves screenshots (--screenshot PNG, repeatable, at --after s and every --every s of the run's clock; the demo
// test and the user guide's pictures) or measures GUI event-loop stalls for S seconds
// (--measure-stalls S, JSON on stdout; docs/benchmarks.md), and quits.
#include <QApplication>
#include <QCommandLineParser>
#include <QElapsedTimer>
#include <QTimer>
#include <iostream>
#include <memory>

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

/// Takes screenshot i once the run's own clock has reached first_s + i * every_s (the run's progress,
/// not the wall clock: on a slow machine the captures wait for the robots to have run that long).
void scheduleScreenshots(MainWindow& window, const QStringList& files, double first_s, double every_s) {
  QTimer::singleShot(500, &window, [&window]() { window.selectRobot(1); });
  auto* poll = new QTimer(&window);
  auto next = std::make_shared<int>(0);
  QObject::connect(poll, &QTimer::timeout, &window, [&window, files, first_s, every_s, next, poll]() {
    morepucks::app::Runtime& rt = window.runtime();
    if (rt.state() != morepucks::app::RuntimeState::running || rt.elapsedSeconds() < first_s + *next * every_s) {
      return;
    }
    const QString& file = files[*next];
    const bool ok = window.grab().save(file);
    std::cout << (ok ? "screenshot: " : "cannot write ") << file.toStdString() << " (run clock " << rt.elapsedSeconds()
              << " s)" << std::endl;
    if (!ok || ++*next == files.size()) {
      poll->stop();
      QApplication::exit(ok ? 0 : 1);
    }
  });
  poll->start(50);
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
      "Save a PNG of the window once the run's clock has reached --after seconds, then quit. Repeat the option "
      "for a series, one every --every seconds of the run's clock",
      "PNG");
  const QCommandLineOption after("after", "Run-clock seconds before the first --screenshot (default 5)", "S", "5");
  const QCommandLineOption every("every", "Run-clock seconds between two --screenshot captures (default 2)", "S", "2");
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
