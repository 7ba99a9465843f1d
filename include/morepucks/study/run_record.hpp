// SPDX-License-Identifier: GPL-3.0-or-later
// The result of one study run and its two forms on disk: a line of runs.jsonl (appended as runs
// finish, what --resume and `study merge` read) and a row of runs.csv (every numeric metric of the
// run's metrics.json under its dotted key, written so it reads back exactly).
#pragma once

#include <istream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "morepucks/study/study_spec.hpp"

namespace morepucks::study {

struct RunRecord {
  RunSpec spec;
  std::string scenario;  ///< the scenario's name
  bool ok = false;
  std::string error;                                     ///< one line when the run failed
  std::optional<bool> success;                           ///< the scenario's success criterion; empty without one
  std::map<std::string, std::optional<double>> metrics;  ///< dotted keys; null as empty
};

/// Every number of a metrics.json document under its dotted key (nested objects joined with '.',
/// booleans as 0/1, null as empty); strings and arrays are left out.
std::map<std::string, std::optional<double>> flattenMetrics(const nlohmann::json& metrics);

nlohmann::json toJson(const RunRecord& record);
/// @throws InvalidArgument naming `where` on a malformed line
RunRecord recordFromJson(const nlohmann::json& j, const std::string& where);
/// Reads runs.jsonl. A last line that is not a whole record (what a run killed mid-write leaves,
/// with or without its newline) is skipped with a warning, and `cut` (when given) set; a line before
/// it that is not a record is refused. A missing file has no records.
/// @throws InvalidArgument naming the file and line of a garbled line, IoError when it cannot be read
std::vector<RunRecord> readRecords(const std::string& path, bool* cut = nullptr);
/// The same over a stream, `source` naming it in messages. @throws InvalidArgument
std::vector<RunRecord> readRecords(std::istream& in, const std::string& source, bool* cut = nullptr);

/// Writes runs.csv: scenario, one column per grid pointer, seed, status, error, success, then every
/// metric key seen in any record, sorted. Records are written in run order. @throws IoError
void writeRunsCsv(const std::string& path, const std::vector<GridAxis>& grid, std::vector<RunRecord> records);

/// Shortest text that reads back as exactly the same double.
std::string exactNumber(double value);

}  // namespace morepucks::study
