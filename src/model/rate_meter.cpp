// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/model/rate_meter.hpp"

#include "morepucks/model/error.hpp"

namespace morepucks {

RateMeter::RateMeter(double window_s) : window_s_(window_s) {
  if (!(window_s > 0.0)) {
    throw InvalidArgument("a rate meter's window must be positive");
  }
}

void RateMeter::forget(double now_s) const {
  while (!stamps_.empty() && stamps_.front() <= now_s - window_s_) {
    stamps_.pop_front();
  }
}

void RateMeter::tick(double t_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  stamps_.push_back(t_s);
  forget(t_s);
}

double RateMeter::rate_hz(double now_s) const {
  std::lock_guard<std::mutex> lock(mutex_);
  forget(now_s);
  if (stamps_.size() < 2 || stamps_.back() <= stamps_.front()) {
    return 0.0;
  }
  return static_cast<double>(stamps_.size() - 1) / (stamps_.back() - stamps_.front());
}

}  // namespace morepucks
