// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/log/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace morepucks::log {

ProgressBar::ProgressBar(std::string label, std::FILE* out)
    : label_(std::move(label)),
      out_(out),
      tty_(::isatty(::fileno(out)) != 0),
      start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() {
  if (!finished_ && tty_) {
    std::fputs("\n", out_);
  }
}

void ProgressBar::update(double fraction, const std::string& detail) {
  const auto now = std::chrono::steady_clock::now();
  fraction = std::clamp(fraction, 0.0, 1.0);
  if (tty_) {
    if (now - last_draw_ < std::chrono::milliseconds(100)) {
      return;
    }
    last_draw_ = now;
    draw(fraction, detail);
  } else {
    const int decile = static_cast<int>(std::floor(fraction * 10.0));
    if (decile > last_decile_) {
      last_decile_ = decile;
      draw(fraction, detail);
    }
  }
}

void ProgressBar::finish(const std::string& detail) {
  if (finished_) {
    return;
  }
  if (tty_ || last_decile_ < 10) {
    last_decile_ = 10;
    draw(1.0, detail);
  }
  if (tty_) {
    std::fputs("\n", out_);
  }
  finished_ = true;
}

void ProgressBar::draw(double fraction, const std::string& detail) {
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(std::lround(fraction * kWidth));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const std::string bar =
      std::string(static_cast<std::size_t>(filled), '#') + std::string(static_cast<std::size_t>(kWidth - filled), '.');
  const std::string line = fmt::format("{} [{}] {:5.1f}% {:6.1f}s {}", label_, bar, fraction * 100.0, elapsed, detail);
  if (tty_) {
    fmt::print(out_, "\r{}\x1b[K", line);
  } else {
    fmt::print(out_, "{}\n", line);
  }
  std::fflush(out_);
}

}  // namespace morepucks::log
