// SPDX-License-Identifier: GPL-3.0-or-later
// Latency and error samples, kept and summarised (log::SampleSummary).
#pragma once

#include <cstddef>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/log/run_metrics.hpp"

namespace morepucks::app {

using log::SampleSummary;
using log::toJson;

/// Collects samples (latencies in ms, errors in mm or degrees) and summarises them. Thread-safe. Keeps at most
/// `capacity` samples (the most recent ones).
class LatencyStats {
 public:
  explicit LatencyStats(std::size_t capacity = 1 << 20) : capacity_(capacity) {}
  void add(double ms);
  std::size_t count() const;
  SampleSummary summarize() const;
  /// toJson(summarize(), unit).
  nlohmann::json summary(const std::string& unit = "ms") const { return toJson(summarize(), unit); }
  double percentile(double p) const;

 private:
  mutable std::mutex mutex_;
  std::vector<double> samples_;
  std::size_t capacity_;
  std::size_t next_ = 0;
  std::size_t total_ = 0;
};

}  // namespace morepucks::app
