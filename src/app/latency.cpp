// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/latency.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace morepucks::app {

void LatencyStats::add(double ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++total_;
  if (samples_.size() < capacity_) {
    samples_.push_back(ms);
  } else {
    samples_[next_] = ms;
    next_ = (next_ + 1) % capacity_;
  }
}

std::size_t LatencyStats::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_;
}

double LatencyStats::percentile(double p) const {
  std::vector<double> s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s = samples_;
  }
  if (s.empty()) {
    return 0.0;
  }
  std::sort(s.begin(), s.end());
  const double rank = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(s.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(rank));
  const auto hi = std::min(lo + 1, s.size() - 1);
  return s[lo] + (s[hi] - s[lo]) * (rank - static_cast<double>(lo));
}

SampleSummary LatencyStats::summarize() const {
  std::vector<double> s;
  SampleSummary out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s = samples_;
    out.count = total_;
  }
  if (s.empty()) {
    return out;
  }
  std::sort(s.begin(), s.end());
  auto pct = [&](double p) {
    const double rank = p / 100.0 * static_cast<double>(s.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(rank));
    const auto hi = std::min(lo + 1, s.size() - 1);
    return s[lo] + (s[hi] - s[lo]) * (rank - static_cast<double>(lo));
  };
  out.mean = std::accumulate(s.begin(), s.end(), 0.0) / static_cast<double>(s.size());
  out.min = s.front();
  out.p50 = pct(50);
  out.p99 = pct(99);
  out.max = s.back();
  return out;
}

}  // namespace morepucks::app
