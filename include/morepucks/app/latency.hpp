// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace morepucks::app {

/// Collects samples (latencies in ms, errors in mm or degrees) and summarises them. Thread-safe. Keeps at most
/// `capacity` samples (the most recent ones).
class LatencyStats {
 public:
  explicit LatencyStats(std::size_t capacity = 1 << 20) : capacity_(capacity) {}
  void add(double ms);
  std::size_t count() const;
  /// {count, mean_<unit>, p50_<unit>, p99_<unit>, max_<unit>}; zeros when empty.
  nlohmann::json summary(const std::string& unit = "ms") const;
  double percentile(double p) const;

 private:
  mutable std::mutex mutex_;
  std::vector<double> samples_;
  std::size_t capacity_;
  std::size_t next_ = 0;
  std::size_t total_ = 0;
};

}  // namespace morepucks::app
