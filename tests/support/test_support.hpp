// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/types.h>

namespace morepucks::test {

/// Path of a file in tests/data/.
std::string dataPath(const std::string& name);
/// Path of a file in the source tree (relative to the repository root).
std::string sourcePath(const std::string& relative);
/// Path of a built executable in <build>/bin/.
std::string binaryPath(const std::string& name);

/// A fresh temporary folder, removed on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// Reads a whole file. Fails the test if it cannot.
std::string readFile(const std::string& path);
/// Writes a whole file.
void writeFile(const std::string& path, const std::string& content);

/// Result of running a command through /bin/sh.
struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr, interleaved
};
CommandResult runCommand(const std::string& command);

/// Deadline for waiting on an event that should come within milliseconds: only a hang reaches it,
/// never a slow (loaded, sanitized) machine. Tests wait for events, they never sleep and hope.
inline constexpr std::chrono::seconds kDeadline{60};
inline constexpr int kDeadlineMs = 60000;

/// Polls `pred` (every millisecond or so) until it returns true or `deadline` has passed; returns
/// the last result. The one wait-for-a-condition helper of the suite: `pred` may also do work
/// between polls (e.g. process Qt events).
template <class Pred, class Rep, class Period>
bool waitFor(Pred&& pred, std::chrono::duration<Rep, Period> deadline) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (!pred()) {
    if (std::chrono::steady_clock::now() >= end) {
      return pred();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}
template <class Pred>
bool waitFor(Pred&& pred) {
  return waitFor(std::forward<Pred>(pred), kDeadline);
}

/// Number of complete lines ('\n'-terminated) in a file; 0 if it does not exist.
std::size_t countLines(const std::string& path);
/// The lines of `text` (without their '\n'; a last line without one included).
std::vector<std::string> splitLines(const std::string& text);

/// A child process (argv[0] is the executable's path) whose stdout and stderr go to one pipe that a
/// thread drains into output(). Lets a test signal the child only after an event it printed.
/// The destructor kills (SIGKILL) and reaps a child that is still running.
class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> argv);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  pid_t pid() const { return pid_; }
  /// Waits until `text` appears in the output; false if the child closed its output first or the
  /// deadline passed.
  bool waitForOutput(const std::string& text, std::chrono::milliseconds deadline = kDeadline);
  void signal(int sig) const;
  /// Waits for the child to end: its exit code, 128 + the signal that killed it, or nullopt if it
  /// was still running at the deadline (it is then killed).
  std::optional<int> wait(std::chrono::milliseconds deadline = kDeadline);
  /// True if the child ended by a signal (valid after wait() returned a value).
  bool signaled() const { return signaled_; }
  /// Everything the child printed so far.
  std::string output() const;

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  bool signaled_ = false;
  int exit_ = -1;
  int fd_ = -1;
  std::thread reader_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::string output_;
  bool eof_ = false;
};

}  // namespace morepucks::test

/// Expects `statement` to throw `exception_type` whose what() contains `substring`.
#define MOREPUCKS_EXPECT_THROW_WITH(statement, exception_type, substring)                                   \
  do {                                                                                                      \
    try {                                                                                                   \
      statement;                                                                                            \
      ADD_FAILURE() << "expected " #exception_type " from " #statement;                                     \
    } catch (const exception_type& e_) {                                                                    \
      EXPECT_NE(std::string(e_.what()).find(substring), std::string::npos) << "message was: " << e_.what(); \
    }                                                                                                       \
  } while (false)
