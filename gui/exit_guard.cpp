// SPDX-License-Identifier: GPL-3.0-or-later
// SIGINT / SIGTERM and exceptions out of event handlers end the GUI's event loop (see exit_guard.hpp).
#include "exit_guard.hpp"

#include <unistd.h>

#include <csignal>
#include <exception>
#include <iostream>

#include <sys/socket.h>

namespace morepucks::gui {

namespace {

int g_pipe[2] = {-1, -1};  // [0] read by the GUI thread, [1] written by the handler

void onSignal(int number) {
  const auto byte = static_cast<unsigned char>(number);
  // Async-signal-safe: one write; a full socket already holds a pending exit.
  [[maybe_unused]] const ssize_t written = ::write(g_pipe[1], &byte, 1);
}

}  // namespace

bool GuardedApplication::notify(QObject* receiver, QEvent* event) {
  try {
    return QApplication::notify(receiver, event);
  } catch (const std::exception& e) {
    std::cerr << "morepucks: error: " << e.what() << " (in an event handler); stopping the robots and exiting\n";
  } catch (...) {
    std::cerr << "morepucks: error: an unknown exception in an event handler; stopping the robots and exiting\n";
  }
  QApplication::exit(1);
  return false;
}

SignalExit::SignalExit(QObject* parent) : QObject(parent) {
  if (::socketpair(AF_UNIX, SOCK_STREAM, 0, g_pipe) != 0) {
    std::cerr << "morepucks: warning: no socket pair for signals; SIGINT/SIGTERM end the GUI without stopping "
                 "the robots\n";
    return;
  }
  notifier_ = std::make_unique<QSocketNotifier>(g_pipe[0], QSocketNotifier::Read);
  connect(notifier_.get(), &QSocketNotifier::activated, this, &SignalExit::onReadable);
  struct sigaction action {};
  action.sa_handler = onSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

SignalExit::~SignalExit() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  notifier_.reset();
  for (int& fd : g_pipe) {
    if (fd >= 0) {
      ::close(fd);
      fd = -1;
    }
  }
}

void SignalExit::onReadable() {
  unsigned char byte = 0;
  if (::read(g_pipe[0], &byte, 1) == 1 && received_ == 0) {
    received_ = byte;
    std::cerr << "morepucks: " << (byte == SIGINT ? "SIGINT" : "SIGTERM") << ": stopping the robots and exiting\n";
    QApplication::exit(130);
  }
}

}  // namespace morepucks::gui
