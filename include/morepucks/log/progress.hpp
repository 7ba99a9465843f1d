// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace morepucks::log {

/// A one-line progress bar on a terminal (stderr by default). On a non-terminal it prints a plain
/// line every 10 %, so CI logs stay readable. Updates are rate-limited; cheap to call every step.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label, std::FILE* out = stderr);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// fraction in [0, 1]; `detail` is shown after the bar.
  void update(double fraction, const std::string& detail = {});
  void finish(const std::string& detail = {});

 private:
  void draw(double fraction, const std::string& detail);

  std::string label_;
  std::FILE* out_;
  bool tty_;
  bool finished_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point last_draw_{};
  std::chrono::steady_clock::time_point start_;
};

}  // namespace morepucks::log
