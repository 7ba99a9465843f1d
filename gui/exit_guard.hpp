// SPDX-License-Identifier: GPL-3.0-or-later
// How the GUI ends when it is not closed by hand: SIGINT and SIGTERM, and an exception thrown out of
// an event handler, leave the event loop the way closing the window does, so that the window and its
// runtime are destroyed before the process exits and every robot is sent stop (stock firmware holds
// the last speed command: a GUI killed without that leaves robots driving).
#pragma once

#include <QApplication>
#include <QObject>
#include <QSocketNotifier>
#include <memory>

namespace morepucks::gui {

/// The QApplication of the `morepucks` executable: an exception out of an event handler (which Qt
/// cannot carry through its event loop) is printed and ends the event loop with exit code 1, instead
/// of terminating the process with the robots still driving.
class GuardedApplication : public QApplication {
 public:
  GuardedApplication(int& argc, char** argv) : QApplication(argc, argv) {}
  bool notify(QObject* receiver, QEvent* event) override;
};

/// SIGINT and SIGTERM end the event loop with exit code 130 (as the CLI's commands do): the handler
/// only writes the signal's number to a socket pair; a QSocketNotifier reads it on the GUI thread.
/// One per process; the handlers are restored to the default when it is destroyed.
class SignalExit : public QObject {
  Q_OBJECT

 public:
  explicit SignalExit(QObject* parent = nullptr);
  ~SignalExit() override;
  SignalExit(const SignalExit&) = delete;
  SignalExit& operator=(const SignalExit&) = delete;

  /// The signal that ended the event loop (0 when none did).
  int received() const { return received_; }

 private:
  void onReadable();
  std::unique_ptr<QSocketNotifier> notifier_;
  int received_ = 0;
};

}  // namespace morepucks::gui
