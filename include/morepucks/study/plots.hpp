// SPDX-License-Identifier: GPL-3.0-or-later
// A study's PNG plots: the distribution of every metric per grid point, every metric against each
// numeric grid parameter (mean ± std), and the mean ± std band over time, across the seeds, of every
// diagnostic the runs logged (from the per-run series files).
#pragma once

#include <string>
#include <vector>

#include "morepucks/study/run_record.hpp"

namespace morepucks::study {

/// Condenses a run's diagnostics.csv to `series_csv` ("t,name,value": per control tick the mean over
/// the robots that reported the name, group rows included; at most `max_ticks` ticks, evenly kept).
/// Nothing is written when the run logged no diagnostics. @throws IoError
void writeRunSeries(const std::string& diagnostics_csv, const std::string& series_csv, std::size_t max_ticks = 200);

/// Writes plots/dist/*.png, plots/vs/<axis>/*.png and plots/time/*.png under `out_dir`; the series
/// files are read from `series_dir` (<index>.csv). Returns the number of files written. @throws IoError
std::size_t writeStudyPlots(const std::string& out_dir, const std::vector<GridAxis>& grid,
                            const std::vector<RunRecord>& records, const std::string& series_dir);

/// A metric or diagnostic name as a file name (letters, digits, '.', '-', '_').
std::string fileStem(const std::string& name);

}  // namespace morepucks::study
