// SPDX-License-Identifier: GPL-3.0-or-later
// A plan of studies (config/studies/*.json) and the one Markdown report it produces: for each study
// its scenario(s), seeds, grid and the metrics it reports, run with runStudy into a folder of its
// own, then every table in one document (docs/thesis-results.md is the thesis plan's report).
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "morepucks/study/study.hpp"

namespace morepucks::study {

struct PlannedStudy {
  std::string name;  ///< folder name under the plan's output
  std::string title;
  std::string text;                  ///< what it reproduces and what to read in its tables (Markdown)
  StudyOptions options;              ///< scenario, compare, seeds, grid (paths resolved)
  std::vector<std::string> metrics;  ///< the dotted metric keys its report tables (and plots) show
  std::vector<std::string> series;   ///< diagnostics whose mean +/- std over time the report plots
};

struct Plan {
  std::string title;
  std::string intro;
  std::string source;  ///< the plan file
  std::vector<PlannedStudy> studies;
};

/// @throws ConfigError naming the file and the JSON pointer of the offending field
Plan loadPlan(const std::string& path);

/// The same over a parsed document, its relative scenario paths resolved against `base` (the plan
/// file's folder). @throws ConfigError naming the document and the field
Plan parsePlan(const JsonDocument& doc, const std::string& base);

struct PlanOptions {
  std::string out_dir;
  std::string report_path;  ///< empty: <out_dir>/report.md
  std::string command;      ///< the command line that produced it, stated at the report's top
  unsigned jobs = 1;
  std::size_t threads_per_run = 1;  ///< each simulated run's threads
  bool progress = true;
  const std::atomic<bool>* interrupt = nullptr;
};

/// Runs every study (resuming what an earlier run of the plan finished) and writes the report; its
/// plots are copied next to it, into a folder named after the report (docs/thesis-results/ for
/// docs/thesis-results.md), and linked from it.
/// Returns false when interrupted (the report is then not written).
bool runPlan(const Plan& plan, const PlanOptions& options);

/// The report of finished studies (their summary.json under out_dir).
std::string planReport(const Plan& plan, const PlanOptions& options);

}  // namespace morepucks::study
