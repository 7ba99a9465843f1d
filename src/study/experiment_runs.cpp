// SPDX-License-Identifier: GPL-3.0-or-later
// Experiments as study runs (see experiment_runs.hpp).
#include "experiment_runs.hpp"

#include <chrono>
#include <filesystem>
#include <thread>

#include <fmt/format.h>

#include "morepucks/app/runtime.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::study {
namespace fs = std::filesystem;

app::Experiment studyExperiment(const app::RunDescription& run) {
  app::Experiment e = app::asExperiment(run);
  if (e.source != app::SourceKind::simulated) {
    throw InvalidArgument(
        fmt::format("{}: a study runs experiments on the simulated arena (\"source\": "
                    "{{\"type\": \"simulated\"}}), not on a camera or a video",
                    e.source_file));
  }
  if (!(e.duration_s > 0.0)) {
    throw InvalidArgument(fmt::format("{}: a study run needs a finite duration_s", e.source_file));
  }
  return e;
}

nlohmann::json runExperiment(const app::Experiment& experiment, const std::string& run_dir,
                             const std::atomic<bool>* interrupt, bool& interrupted) {
  log::prepareOutputDir(run_dir, "poses.csv", true);
  app::Runtime runtime(experiment, run_dir);
  runtime.start();
  // The run is real time: wait for its end (or Ctrl-C), looking every 50 ms.
  while (!runtime.finished() && !(interrupt != nullptr && interrupt->load())) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  interrupted = !runtime.finished();
  runtime.stop();
  if (const std::string failure = runtime.failure(); !failure.empty()) {
    throw IoError(fmt::format("{}: {}", run_dir, failure));  // a failed run, not a result
  }
  return runtime.metrics();
}

}  // namespace morepucks::study
