// SPDX-License-Identifier: GPL-3.0-or-later
// The guardian: a small separate process that stops stock-firmware robots when the program that
// drives them dies. Forked (in its own session, SIGINT/SIGHUP/SIGTERM ignored) at the first robot
// port a program opens once enable() was called, it holds duplicates of the ports' descriptors,
// passed over a Unix socket as each port opens, and the socket's other end. When that end closes
// without a goodbye (SIGKILL, a crash, the OOM killer), it writes every port's stop and repeats it
// until the robot's reply confirms it or 30 s pass. It also takes over a port the program closed
// with its stop unconfirmed. The child runs only async-signal-safe system calls on memory laid out
// before the fork. docs/protocol.md §4.5 states what it does and its limits.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace morepucks::comm {

class Guardian {
 public:
  /// How often a guardian repeats an unconfirmed stop, and for how long at most.
  static constexpr int kRetryMs = 250;
  static constexpr int kGiveUpMs = 30000;
  /// Largest stop and confirmation it keeps per port.
  static constexpr std::size_t kMaxStopBytes = 64;
  static constexpr std::size_t kMaxConfirmBytes = 16;

  /// The process's guardian.
  static Guardian& instance();

  /// Allows the guardian in this process: it starts at the next guard(). The front ends that open
  /// robot ports (link, run, study, the GUI) call this first. Idempotent. The environment variable
  /// MOREPUCKS_NO_GUARDIAN=1 refuses it (to test a robot's own motor watchdog alone).
  void enable();
  bool enabled() const;

  /// Hands the guardian a duplicate of `fd` (a robot port just opened) with the bytes that stop its
  /// robot from any parser state and the reply text that confirms them (`e,0,0\r` for the e-puck's
  /// text E). Returns a token for release()/handOver(), 0 when the port is not guarded (not enabled,
  /// no descriptor, the guardian could not start: logged once). A port of the same device that the
  /// guardian is still stopping is dropped: the new link's connection stops the robot itself.
  std::uint32_t guard(int fd, const std::vector<std::uint8_t>& stop, const std::string& confirmation,
                      const std::string& name);
  /// The link closed the port with the robot's stop confirmed: the guardian closes its duplicate.
  void release(std::uint32_t token);
  /// The link closed the port without a confirmed stop: the guardian repeats the stop until the
  /// robot confirms it (or kGiveUpMs).
  void handOver(std::uint32_t token);
  /// A clean exit: the guardian closes every duplicate it is not still stopping and ends once those
  /// are done. Nothing is stopped by a goodbye.
  void goodbye();
  /// The guardian's process id, 0 before it started (or after a goodbye).
  int pid() const;

  Guardian(const Guardian&) = delete;
  Guardian& operator=(const Guardian&) = delete;

 private:
  Guardian() = default;
  bool startLocked();
  bool sendLocked(std::uint32_t kind, std::uint32_t token, int fd, const std::vector<std::uint8_t>& stop,
                  const std::string& confirmation, const std::string& name);

  mutable std::mutex mutex_;
  bool enabled_ = false;
  bool failed_ = false;
  int socket_ = -1;
  int pid_ = 0;
  std::uint32_t next_token_ = 1;
};

}  // namespace morepucks::comm
