// SPDX-License-Identifier: GPL-3.0-or-later
// Latency and error samples: their summary as a struct and as JSON.
#pragma once

#include <cstddef>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace morepucks::app {

/// What a set of samples looks like (zeros when empty).
struct SampleSummary {
  std::size_t count = 0;  ///< every sample added, also those no longer kept
  double mean = 0.0;
  double min = 0.0;
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};

/// {count, mean_<unit>, min_<unit>, p50_<unit>, p99_<unit>, max_<unit>}.
nlohmann::json toJson(const SampleSummary& s, const std::string& unit = "ms");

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
