// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>

namespace morepucks::log {

/// Creates (with parents) and returns a fresh folder `<parent>/<stem>-YYYYmmdd-HHMMSS[-k]` that did
/// not exist before, so a second run never overwrites the first. @throws IoError
std::string createUniqueRunDir(const std::string& parent, const std::string& stem);

/// Creates `dir` (with parents) if needed. Fails when `dir` exists and already holds `marker_file`
/// (the output of an earlier run), unless `overwrite`. @throws IoError
void prepareOutputDir(const std::string& dir, const std::string& marker_file, bool overwrite);

/// A run folder's "RUNNING" marker: made when a run starts (holding the process id and the start
/// time) and removed by finish() once its last output (metrics.json) is written. A folder that still
/// holds it was cut short (killed, crashed or failed): its CSV logs read to their last whole line,
/// log.txt holds what was logged up to the end, and metrics.json is absent (an earlier run's is
/// removed when the marker is made). `study --resume` finishes a study whose folder holds one.
class RunningMarker {
 public:
  static constexpr const char* kFileName = "RUNNING";
  /// @throws IoError when the marker cannot be written
  explicit RunningMarker(const std::string& dir);
  RunningMarker(const RunningMarker&) = delete;
  RunningMarker& operator=(const RunningMarker&) = delete;
  /// The run ended cleanly: the marker goes.
  void finish();

 private:
  std::string path_;
};

}  // namespace morepucks::log
