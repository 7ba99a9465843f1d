// SPDX-License-Identifier: GPL-3.0-or-later
// Batch studies: a scenario (and optionally a second one on the same seeds, for paired results) run
// for every grid point and seed, on parallel threads, into runs.jsonl, runs.csv, summary.json and
// summary.md; shards of a study merged into the same files. See docs/studies.md.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "morepucks/model/json_reader.hpp"
#include "morepucks/study/study_spec.hpp"

namespace morepucks::study {

struct StudyOptions {
  std::string scenario_path;                ///< or an experiment file, with `experiments`
  std::optional<std::string> compare_path;  ///< --compare: the paired scenario B
  /// The files are experiments on the simulated arena (emulated e-pucks, rendered camera, real
  /// tracker and links), run one at a time in real time, instead of scenarios.
  bool experiments = false;
  std::vector<std::uint64_t> seeds{1};
  std::vector<GridAxis> grid;
  unsigned jobs = 1;
  std::size_t threads_per_run = 1;           ///< each simulated run's threads (sim::SimulationOptions)
  std::optional<std::pair<int, int>> shard;  ///< K/N
  std::string out_dir;
  bool keep_runs = false;  ///< keep each run's folder under runs/
  bool resume = false;     ///< skip the runs runs.jsonl already holds
  bool progress = true;
  const std::atomic<bool>* interrupt = nullptr;
  /// Called (from the calling thread) as runs finish: finished now, to run now.
  std::function<void(std::size_t done, std::size_t total)> on_progress;
};

struct StudyOutcome {
  std::size_t runs = 0;     ///< of this study (or shard)
  std::size_t done = 0;     ///< finished now, ok or failed
  std::size_t failed = 0;   ///< among all finished
  std::size_t skipped = 0;  ///< already finished (--resume)
  bool interrupted = false;
};

/// @throws InvalidArgument / ConfigError for a bad scenario, grid or folder (a run's own failure is
/// a failed row, not an exception); IoError when the outputs cannot be written
StudyOutcome runStudy(const StudyOptions& options);

/// The "study" object of a parsed study.json (what --resume compares and merge combines).
/// @throws InvalidArgument naming the document when it has none
nlohmann::json studyOfDocument(const JsonDocument& doc);

/// The grid a study object states, as `--set` axes. @throws InvalidArgument naming `source`
std::vector<GridAxis> studyGrid(const nlohmann::json& study, const std::string& source);

/// Combines the folders of the shards of one study into `out_dir`: the same runs.csv and
/// summary.json as the unsharded study. @throws InvalidArgument when they are not shards of one study
void mergeStudies(const std::vector<std::string>& dirs, const std::string& out_dir);

}  // namespace morepucks::study
