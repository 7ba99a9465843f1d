// SPDX-License-Identifier: GPL-3.0-or-later
// Latency and error samples, summarised (log::SampleSummary) in bounded memory: count, mean, min
// and max exact, percentiles from logarithmic buckets 0.1 % wide.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "morepucks/log/run_metrics.hpp"

namespace morepucks::app {

using log::SampleSummary;
using log::toJson;

/// Collects samples (latencies in ms, errors in mm or degrees, all >= 0) and summarises them.
/// Thread-safe. Memory grows with the number of distinct 0.1 % buckets the samples fall in (a few
/// hundred in practice), not with their number: a 30-minute run of 16 robots adds nearly 900 000
/// tracking errors, which kept one by one took 7 MB per statistic (tests/soak found it).
class LatencyStats {
 public:
  /// A percentile is within this relative error of the sample of its rank, floor(p / 100 * (n - 1))
  /// (the lower neighbour of the exact interpolation), and within [min, max]; values below
  /// kSmallest count as 0.
  static constexpr double kRelativeResolution = 0.001;
  static constexpr double kSmallest = 1e-9;

  void add(double value);
  std::size_t count() const;
  SampleSummary summarize() const;
  /// toJson(summarize(), unit).
  nlohmann::json summary(const std::string& unit = "ms") const { return toJson(summarize(), unit); }
  double percentile(double p) const;

 private:
  /// The p-th percentile (0..100) with the lock held.
  double percentileLocked(double p) const;

  mutable std::mutex mutex_;
  std::map<std::int32_t, std::uint64_t> buckets_;  ///< bucket index -> samples (index 0: below kSmallest)
  std::uint64_t total_ = 0;
  double sum_ = 0.0;
  double min_ = 0.0;
  double max_ = 0.0;
};

}  // namespace morepucks::app
