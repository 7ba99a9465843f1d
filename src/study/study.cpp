// SPDX-License-Identifier: GPL-3.0-or-later
// Running a study's runs on a pool of threads, resuming, writing the tables, merging shards.
#include "morepucks/study/study.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "morepucks/app/run_description.hpp"
#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/log_format.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/log/progress.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/sim/sim_runner.hpp"
#include "morepucks/study/plots.hpp"
#include "morepucks/study/run_record.hpp"
#include "morepucks/study/summary.hpp"

#include "experiment_runs.hpp"

namespace morepucks::study {
namespace fs = std::filesystem;

namespace {

/// One run description of the study, and the runner its runs take (the study's "experiment": the
/// simulated arena in real time; its "scenario": the simulator), whatever the file's own kind.
struct Loaded {
  std::string path;
  nlohmann::json document;
  bool on_arena = false;
};

/// The run description (read as what it is) as its runner takes it (a broken file stops the study
/// at once): the simulator's scenario, or nullopt after checking the experiment for the arena.
std::optional<sim::Scenario> parse(const Loaded& l, const nlohmann::json& doc, std::uint64_t seed) {
  const app::RunDescription run = app::parseRun(doc, l.path, seed);
  if (l.on_arena) {
    (void)studyExperiment(run);
    return std::nullopt;
  }
  return app::asScenario(run);
}

/// What identifies a study (shards and resumed runs must agree on it).
nlohmann::json describeStudy(const StudyOptions& o, const std::vector<Loaded>& scenarios) {
  nlohmann::json grid = nlohmann::json::array();
  for (const auto& a : o.grid) {
    grid.push_back({{"pointer", a.pointer}, {"values", a.values}});
  }
  nlohmann::json docs = nlohmann::json::array();
  for (const auto& s : scenarios) {
    docs.push_back({{"path", s.path}, {"document", s.document}});
  }
  return {{"scenarios", docs}, {"experiments", o.experiments}, {"seeds", o.seeds}, {"grid", grid}};
}

RunRecord execute(const RunSpec& spec, const Loaded& scenario, const std::vector<GridAxis>& grid,
                  const std::string& run_dir, const std::string& series_csv, const std::atomic<bool>* interrupt,
                  std::size_t threads, bool& interrupted) {
  RunRecord r;
  r.spec = spec;
  r.scenario = scenario.document.value("name", app::toString(app::runKindOf(scenario.document)));
  if (scenario.on_arena) {
    try {
      const app::Experiment e =
          studyExperiment(app::parseRun(applyPoint(scenario.document, grid, spec.values), scenario.path, spec.seed));
      r.scenario = e.name;
      r.metrics = flattenMetrics(runExperiment(e, run_dir, interrupt, interrupted));
      writeRunSeries(log::findLogFile(run_dir, "diagnostics.csv"), series_csv);
      r.ok = true;
    } catch (const IoError&) {
      throw;  // (the machine's, not the run's: a full disk stops the study)
    } catch (const std::exception& e) {
      r.error = e.what();
      r.metrics.clear();
    }
    return r;
  }
  try {
    const sim::Scenario s = *parse(scenario, applyPoint(scenario.document, grid, spec.values), spec.seed);
    r.scenario = s.name;
    sim::SimulationOptions o;
    o.out_dir = run_dir;
    o.progress = false;
    o.plot = false;
    o.overwrite = true;
    o.console_log = false;
    o.interrupt = interrupt;
    o.threads = threads;
    const log::RunMetrics m = sim::runSimulation(s, o);
    interrupted = m.simulator->interrupted;
    const auto metrics = JsonDocument::loadFile((fs::path(run_dir) / "metrics.json").string()).root().raw();
    r.metrics = flattenMetrics(metrics);
    writeRunSeries(log::findLogFile(run_dir, "diagnostics.csv"), series_csv);
    if (metrics.contains("success") && metrics.at("success").is_boolean()) {
      r.success = metrics.at("success").get<bool>();
    }
    r.ok = true;
  } catch (const IoError&) {
    throw;  // (the machine's, not the run's: a full disk stops the study)
  } catch (const std::exception& e) {
    r.ok = false;
    r.error = e.what();
    r.metrics.clear();
  }
  return r;
}

void writeTables(const std::string& out, const std::vector<GridAxis>& grid, const std::vector<RunRecord>& records,
                 const std::string& series_dir) {
  writeRunsCsv((fs::path(out) / "runs.csv").string(), grid, records);
  std::error_code ec;
  fs::remove_all(fs::path(out) / "plots", ec);  // plots of runs that are no longer there go too
  writeStudyPlots(out, grid, records, series_dir);
  const nlohmann::json summary = summarize(grid, records);
  log::writeFileAtomically((fs::path(out) / "summary.json").string(), summary.dump(2) + "\n");
  log::writeFileAtomically((fs::path(out) / "summary.md").string(), summaryMarkdown(summary));
}

/// A pointer to a field the scenario format does not have (a typo) is an error of the study; a
/// value the reader refuses only fails the runs that use it.
void checkField(const GridAxis& axis, const Loaded& l) {
  try {
    parse(l, applyPoint(l.document, {axis}, {axis.values.front()}), 1);
  } catch (const ConfigError& e) {
    const bool on_the_way = axis.pointer.compare(0, e.pointer().size(), e.pointer()) == 0;
    if (on_the_way && e.problem().rfind("unknown field", 0) == 0) {
      throw InvalidArgument(fmt::format("--set {}: {}", axis.pointer, e.what()));
    }
  }
}

std::vector<Loaded> loadScenarios(const StudyOptions& o) {
  std::vector<Loaded> out;
  for (const std::string& path : {o.scenario_path, o.compare_path.value_or("")}) {
    if (path.empty()) {
      continue;
    }
    Loaded l{path, JsonDocument::loadFile(path).root().raw(), o.experiments};
    parse(l, l.document, 1);
    for (const auto& axis : o.grid) {
      checkAxis(axis, l.document, path);
      checkField(axis, l);
    }
    out.push_back(std::move(l));
  }
  return out;
}

/// runs.jsonl holding `records` alone, replaced atomically.
void rewriteRecords(const std::string& path, const std::vector<RunRecord>& records) {
  std::string lines;
  for (const auto& r : records) {
    lines += toJson(r).dump() + "\n";
  }
  log::writeFileAtomically(path, lines);
}

/// The "study" of a study folder's study.json. @throws InvalidArgument when it has none
nlohmann::json studyIn(const std::string& folder) {
  const std::string path = (fs::path(folder) / "study.json").string();
  return studyOfDocument(JsonDocument::loadFile(path));
}

/// Creates the folder or, with --resume, checks it holds this very study.
void prepareFolder(const StudyOptions& o, const nlohmann::json& study) {
  const fs::path spec = fs::path(o.out_dir) / "study.json";
  if (fs::exists(spec)) {
    if (!o.resume) {
      throw InvalidArgument(
          fmt::format("{} already holds a study; give --resume to finish it, or another --out", o.out_dir));
    }
    if (studyIn(o.out_dir) != study) {
      throw InvalidArgument(
          fmt::format("--resume: {} holds another study (scenario, seeds or grid differ)", o.out_dir));
    }
    return;
  }
  fs::create_directories(fs::path(o.out_dir) / "series");
  nlohmann::json j{{"study", study}};
  if (o.shard) {
    j["shard"] = {o.shard->first, o.shard->second};
  }
  log::writeFileAtomically(spec.string(), j.dump(2) + "\n");
}

}  // namespace

StudyOutcome runStudy(const StudyOptions& o) {
  const std::vector<Loaded> scenarios = loadScenarios(o);
  const nlohmann::json study = describeStudy(o, scenarios);
  std::vector<RunSpec> runs = enumerateRuns(o.grid, o.seeds, static_cast<int>(scenarios.size()));
  if (o.shard) {
    runs = shardOf(runs, *o.shard);
  }
  prepareFolder(o, study);
  log::RunningMarker running(o.out_dir);  // until every run is recorded and the tables written
  const std::string jsonl = (fs::path(o.out_dir) / "runs.jsonl").string();
  bool cut = false;
  std::vector<RunRecord> records = readRecords(jsonl, &cut);
  if (cut) {
    rewriteRecords(jsonl, records);  // (the cut line goes: new records must not be glued to it)
  }
  std::set<std::size_t> finished;
  for (const auto& r : records) {
    finished.insert(r.spec.index);
  }
  StudyOutcome out;
  out.runs = runs.size();
  std::vector<RunSpec> todo;
  for (const auto& r : runs) {
    if (finished.count(r.index) == 0) {
      todo.push_back(r);
    }
  }
  out.skipped = runs.size() - todo.size();

  std::mutex mutex;  // records, the jsonl file, the counters
  std::condition_variable changed;
  std::ofstream file(jsonl, std::ios::app);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stopped{false};
  std::string io_error;  // the first run that could not write its files (mutex)
  unsigned idle = 0;     // workers that have finished (mutex)
  const auto worker = [&]() {
    for (std::size_t i = next++; i < todo.size() && !stopped; i = next++) {
      const RunSpec& spec = todo[i];
      const std::string dir = (fs::path(o.out_dir) / "runs" / std::to_string(spec.index)).string();
      bool interrupted = false;
      RunRecord r;
      try {
        r = execute(spec, scenarios[static_cast<std::size_t>(spec.scenario)], o.grid, dir,
                    (fs::path(o.out_dir) / "series" / (std::to_string(spec.index) + ".csv")).string(), o.interrupt,
                    o.threads_per_run, interrupted);
      } catch (const IoError& e) {  // a log that cannot be written (a full disk): no more runs
        std::lock_guard<std::mutex> lock(mutex);
        if (io_error.empty()) {
          io_error = e.what();
        }
        stopped = true;
        interrupted = true;  // (not recorded: --resume runs it again)
      }
      if (!o.keep_runs) {
        std::error_code ec;
        fs::remove_all(dir, ec);
      }
      if (o.interrupt != nullptr && o.interrupt->load()) {
        stopped = true;  // Ctrl-C: no new runs
      }
      if (interrupted) {
        continue;  // cut short: not finished, --resume runs it again
      }
      std::lock_guard<std::mutex> lock(mutex);
      file << toJson(r).dump() << "\n" << std::flush;
      out.done += 1;
      records.push_back(std::move(r));
      changed.notify_all();
    }
    std::lock_guard<std::mutex> lock(mutex);
    ++idle;
    changed.notify_all();
  };
  std::vector<std::thread> pool;
  // Experiments run in real time on emulated robots: one at a time, so none slows another down.
  const unsigned jobs =
      o.experiments
          ? 1U
          : std::max(1U, std::min<unsigned>(o.jobs, static_cast<unsigned>(std::max<std::size_t>(1, todo.size()))));
  for (unsigned k = 0; k < jobs; ++k) {
    pool.emplace_back(worker);
  }
  {
    log::ProgressBar bar(fmt::format("study {} runs", todo.size()));
    const auto start = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mutex);
    while (idle < pool.size()) {
      changed.wait_for(lock, std::chrono::seconds(1));  // a run finished, a worker ended, or the bar's ETA
      const std::size_t done = out.done;
      if (o.on_progress) {
        o.on_progress(done, todo.size());
      }
      if (o.progress && done > 0) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        bar.update(static_cast<double>(done) / static_cast<double>(todo.size()),
                   fmt::format("{}/{} runs, ETA {:.0f} s", done, todo.size(),
                               elapsed / static_cast<double>(done) * static_cast<double>(todo.size() - done)));
      }
    }
    lock.unlock();
    for (auto& t : pool) {
      t.join();
    }
    if (o.progress) {
      bar.finish(fmt::format("{} runs", out.done));
    }
  }
  file.close();
  if (!io_error.empty()) {
    throw IoError(fmt::format("{}; the study stopped with {} of {} runs recorded (--resume finishes it)", io_error,
                              records.size(), runs.size()));
  }
  out.interrupted = stopped;
  for (const auto& r : records) {
    out.failed += r.ok ? 0 : 1;
  }
  writeTables(o.out_dir, o.grid, records, (fs::path(o.out_dir) / "series").string());
  if (!out.interrupted && records.size() >= runs.size()) {
    running.finish();  // (an interrupted study keeps it: --resume finishes it)
  }
  return out;
}

nlohmann::json studyOfDocument(const JsonDocument& doc) {
  const auto& spec = doc.root().raw();
  if (!spec.is_object() || !spec.contains("study") || !spec.at("study").is_object()) {
    throw InvalidArgument(fmt::format("{}: not a study's study.json (no \"study\" object)", doc.source()));
  }
  return spec.at("study");
}

std::vector<GridAxis> studyGrid(const nlohmann::json& study, const std::string& source) {
  std::vector<GridAxis> grid;
  try {
    for (const auto& a : study.at("grid")) {
      grid.push_back({a.at("pointer").get<std::string>(), a.at("values").get<std::vector<nlohmann::json>>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(
        fmt::format("{}: the study's grid is not a list of {{pointer, values}} ({})", source, e.what()));
  }
  return grid;
}

void mergeStudies(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) {
    throw InvalidArgument("study merge: give the shard folders");
  }
  std::optional<nlohmann::json> study;
  std::vector<RunRecord> records;
  std::set<std::size_t> seen;
  for (const auto& d : dirs) {
    const nlohmann::json here = studyIn(d);
    if (study && here != *study) {
      throw InvalidArgument(fmt::format("study merge: {} holds another study than {}", d, dirs.front()));
    }
    study = here;
    for (auto& r : readRecords((fs::path(d) / "runs.jsonl").string())) {
      if (!seen.insert(r.spec.index).second) {
        throw InvalidArgument(fmt::format("study merge: run {} is in two folders ({} among them)", r.spec.index, d));
      }
      records.push_back(std::move(r));
    }
  }
  const std::vector<GridAxis> grid = studyGrid(*study, (fs::path(dirs.front()) / "study.json").string());
  fs::create_directories(out_dir);
  log::writeFileAtomically((fs::path(out_dir) / "study.json").string(),
                           nlohmann::json{{"study", *study}}.dump(2) + "\n");
  std::sort(records.begin(), records.end(),
            [](const RunRecord& a, const RunRecord& b) { return a.spec.index < b.spec.index; });
  rewriteRecords((fs::path(out_dir) / "runs.jsonl").string(), records);
  fs::create_directories(fs::path(out_dir) / "series");
  for (const auto& d : dirs) {
    for (const auto& f : fs::directory_iterator(fs::path(d) / "series")) {
      fs::copy_file(f.path(), fs::path(out_dir) / "series" / f.path().filename(), fs::copy_options::overwrite_existing);
    }
  }
  writeTables(out_dir, grid, records, (fs::path(out_dir) / "series").string());
}

}  // namespace morepucks::study
