// SPDX-License-Identifier: GPL-3.0-or-later
// Statistics of a study's runs: per metric and grid point (and scenario) the distribution, the
// success rate, and with a comparison the paired differences B - A; as summary.json and summary.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/study/run_record.hpp"

namespace morepucks::study {

struct Stats {
  std::size_t n = 0;
  double mean = 0.0;
  std::optional<double> std;  ///< sample standard deviation (n - 1); empty for n < 2
  double median = 0.0;
  double min = 0.0;
  double max = 0.0;
  double p5 = 0.0;  ///< linear interpolation between order statistics (position p (n - 1))
  double p95 = 0.0;
};
/// @throws InvalidArgument on an empty sample
Stats describe(std::vector<double> values);
nlohmann::json toJson(const Stats& s);

/// summary.json: "grid" (pointers), "points": [{values, scenario, runs, failed, success_rate,
/// metrics: {key: stats}}], and with two scenarios "comparison": [{values, metrics: {key:
/// {difference: stats of B - A, relative_mean_of_ratios, relative_of_means, pairs}}}].
nlohmann::json summarize(const std::vector<GridAxis>& grid, const std::vector<RunRecord>& records);
/// The summary as Markdown tables (one per grid point and scenario, one per comparison).
std::string summaryMarkdown(const nlohmann::json& summary);

}  // namespace morepucks::study
