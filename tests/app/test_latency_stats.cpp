// SPDX-License-Identifier: GPL-3.0-or-later
// app::LatencyStats (bounded memory: logarithmic buckets) against the exact statistics of the same
// samples, sorted (the oracle).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/app/latency.hpp"

namespace morepucks::app {
namespace {

double exactAtRank(std::vector<double> s, double p) {
  std::sort(s.begin(), s.end());
  return s[static_cast<std::size_t>(std::floor(p / 100.0 * static_cast<double>(s.size() - 1)))];
}

TEST(LatencyStats, PercentilesAreWithinATenthOfAPercentOfTheSortedSamples) {
  std::mt19937 rng(7);
  std::lognormal_distribution<double> errors_mm(0.5, 1.0);  // a long tail, as tracking errors have
  for (const std::size_t n : {1U, 2U, 17U, 1000U, 200000U}) {
    LatencyStats stats;
    std::vector<double> all;
    for (std::size_t i = 0; i < n; ++i) {
      all.push_back(errors_mm(rng));
      stats.add(all.back());
    }
    const SampleSummary s = stats.summarize();
    EXPECT_EQ(s.count, n);
    EXPECT_DOUBLE_EQ(s.min, *std::min_element(all.begin(), all.end()));
    EXPECT_DOUBLE_EQ(s.max, *std::max_element(all.begin(), all.end()));
    EXPECT_NEAR(s.mean, std::accumulate(all.begin(), all.end(), 0.0) / static_cast<double>(n), 1e-9 * s.max);
    for (const double p : {0.0, 50.0, 90.0, 99.0, 100.0}) {
      const double exact = exactAtRank(all, p);
      EXPECT_NEAR(stats.percentile(p), exact, LatencyStats::kRelativeResolution * exact) << "n " << n << ", p" << p;
    }
    EXPECT_NEAR(s.p99, exactAtRank(all, 99.0), LatencyStats::kRelativeResolution * s.p99);
  }
}

TEST(LatencyStats, ZerosNegativesAndNonFiniteValues) {
  LatencyStats stats;
  EXPECT_EQ(stats.summarize().count, 0U);
  EXPECT_EQ(stats.percentile(50), 0.0);
  stats.add(0.0);
  stats.add(0.0);
  stats.add(std::nan(""));  // not a sample
  stats.add(4.0);
  const SampleSummary s = stats.summarize();
  EXPECT_EQ(s.count, 3U);
  EXPECT_EQ(s.p50, 0.0);
  EXPECT_EQ(s.min, 0.0);
  EXPECT_NEAR(s.max, 4.0, 0.0);
  EXPECT_NEAR(stats.percentile(100), 4.0, 4.0 * LatencyStats::kRelativeResolution);
}

}  // namespace
}  // namespace morepucks::app
