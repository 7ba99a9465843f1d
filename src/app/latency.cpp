// SPDX-License-Identifier: GPL-3.0-or-later
// Latency and error samples in logarithmic buckets (see latency.hpp).
#include "morepucks/app/latency.hpp"

#include <algorithm>
#include <cmath>

namespace morepucks::app {

namespace {

const double kLogStep = std::log1p(2.0 * LatencyStats::kRelativeResolution);

/// The bucket of a value: 0 below kSmallest, else 1 + floor(log(v / kSmallest) / kLogStep).
std::int32_t bucketOf(double v) {
  if (!(v >= LatencyStats::kSmallest)) {
    return 0;
  }
  return 1 + static_cast<std::int32_t>(std::floor(std::log(v / LatencyStats::kSmallest) / kLogStep));
}

/// A bucket's value: the geometric middle of its bounds (0 for bucket 0); within
/// kRelativeResolution of every value in it.
double valueOf(std::int32_t bucket) {
  if (bucket == 0) {
    return 0.0;
  }
  return LatencyStats::kSmallest * std::exp((static_cast<double>(bucket - 1) + 0.5) * kLogStep);
}

}  // namespace

void LatencyStats::add(double value) {
  if (!std::isfinite(value)) {
    return;  // (a non-finite latency or error is not a sample)
  }
  std::lock_guard<std::mutex> lock(mutex_);
  min_ = total_ == 0 ? value : std::min(min_, value);
  max_ = total_ == 0 ? value : std::max(max_, value);
  ++total_;
  sum_ += value;
  ++buckets_[bucketOf(value)];
}

std::size_t LatencyStats::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_;
}

double LatencyStats::percentileLocked(double p) const {
  if (total_ == 0) {
    return 0.0;
  }
  // The sample of rank floor(p / 100 * (n - 1)), as the exact interpolation's lower neighbour.
  const auto rank =
      static_cast<std::uint64_t>(std::floor(std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(total_ - 1)));
  std::uint64_t seen = 0;
  for (const auto& [bucket, n] : buckets_) {
    seen += n;
    if (seen > rank) {
      return std::clamp(valueOf(bucket), min_, max_);
    }
  }
  return max_;
}

double LatencyStats::percentile(double p) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return percentileLocked(p);
}

SampleSummary LatencyStats::summarize() const {
  std::lock_guard<std::mutex> lock(mutex_);
  SampleSummary out;
  out.count = total_;
  if (total_ == 0) {
    return out;
  }
  out.mean = sum_ / static_cast<double>(total_);
  out.min = min_;
  out.p50 = percentileLocked(50);
  out.p99 = percentileLocked(99);
  out.max = max_;
  return out;
}

}  // namespace morepucks::app
