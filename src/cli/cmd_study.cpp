// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli study --scenario FILE [--seeds A-B|N] [--set POINTER=VALUES]... [--compare FILE2]
//                     [--jobs J] [--shard K/N] [--keep-runs] [--resume] [--out DIR]
// morepucks-cli study merge DIR... --out DIR
#include <memory>
#include <thread>

#include <fmt/format.h>

#include "morepucks/log/output_dir.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/study/plan.hpp"
#include "morepucks/study/study.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

namespace {
struct StudyArgs {
  std::string scenario;
  std::string experiment;
  std::string compare;
  std::string seeds = "10";
  std::vector<std::string> sets;
  unsigned jobs = 0;
  std::size_t threads = 1;
  std::string shard;
  std::string out;
  bool keep_runs = false;
  bool resume = false;
  bool no_progress = false;
  std::string plan;
  std::string report;
  std::vector<std::string> merge_dirs;
  std::string merge_out;
};

int runPlanCommand(const StudyArgs& a) {
  if (!a.scenario.empty() || !a.experiment.empty() || !a.sets.empty() || !a.compare.empty() || !a.shard.empty()) {
    throw InvalidArgument(
        "--plan takes its scenarios, seeds and grids from the plan file; give only --out, --report, --jobs");
  }
  const study::Plan plan = study::loadPlan(a.plan);
  study::PlanOptions o;
  o.out_dir = a.out.empty() ? log::createUniqueRunDir("runs", "plan") : a.out;
  o.report_path = a.report;
  o.command = fmt::format("morepucks-cli study --plan {} --out {}{}", a.plan, o.out_dir,
                          a.report.empty() ? std::string() : " --report " + a.report);
  o.jobs = a.jobs == 0 ? std::max(1U, std::thread::hardware_concurrency()) : a.jobs;
  o.threads_per_run = a.threads;
  o.progress = !a.no_progress;
  o.interrupt = &interruptRequested();
  if (!study::runPlan(plan, o)) {
    fmt::print("interrupted: run the same command again to finish (finished runs are kept)\n");
    return kExitInterrupted;
  }
  fmt::print("report:     {}\n", a.report.empty() ? o.out_dir + "/report.md" : a.report);
  return 0;
}

int runStudyCommand(const StudyArgs& a) {
  if (!a.plan.empty()) {
    return runPlanCommand(a);
  }
  if (a.scenario.empty() == a.experiment.empty()) {
    throw InvalidArgument("give --scenario or --experiment (or --plan, or use `study merge`)");
  }
  study::StudyOptions o;
  o.scenario_path = a.scenario.empty() ? a.experiment : a.scenario;
  o.experiments = !a.experiment.empty();
  if (!a.compare.empty()) {
    o.compare_path = a.compare;
  }
  o.seeds = study::parseSeeds(a.seeds);
  for (const auto& s : a.sets) {
    o.grid.push_back(study::parseSet(s));
  }
  o.jobs = a.jobs == 0 ? std::max(1U, std::thread::hardware_concurrency()) : a.jobs;
  o.threads_per_run = a.threads;
  if (!a.shard.empty()) {
    o.shard = study::parseShard(a.shard);
  }
  o.out_dir = a.out.empty() ? log::createUniqueRunDir("runs", "study") : a.out;
  o.keep_runs = a.keep_runs;
  o.resume = a.resume;
  o.progress = !a.no_progress;
  o.interrupt = &interruptRequested();
  const auto r = study::runStudy(o);
  fmt::print("{} runs: {} done now, {} already done, {} failed\n", r.runs, r.done, r.skipped, r.failed);
  fmt::print("tables:     {}/runs.csv, summary.json, summary.md\n", o.out_dir);
  if (r.interrupted) {
    fmt::print("interrupted: the finished runs are kept; run the same command with --resume --out {} to finish\n",
               o.out_dir);
    return kExitInterrupted;
  }
  return 0;
}
}  // namespace

void addStudyCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("study", "Run a scenario over many seeds and a parameter grid; statistics");
  auto a = std::make_shared<StudyArgs>();
  sub->add_option("--scenario", a->scenario, "Scenario JSON")->check(inputFile());
  sub->add_option("--experiment", a->experiment,
                  "Or an experiment on the simulated arena, run in real time once per seed (--compare: another one)")
      ->check(inputFile());
  sub->add_option("--plan", a->plan, "A plan of studies (config/studies/*.json): runs them all, writes one report")
      ->check(inputFile());
  sub->add_option("--report", a->report, "With --plan: where the Markdown report goes (default: <out>/report.md)");
  sub->add_option("--seeds", a->seeds, "Seeds: A-B (inclusive) or N (1..N)")->capture_default_str();
  sub->add_option("--set", a->sets, "POINTER=[values]: a grid axis (JSON pointer into the scenario); repeatable");
  sub->add_option("--compare", a->compare, "A second scenario run on the same seeds and grid (paired results)")
      ->check(inputFile());
  sub->add_option("--jobs", a->jobs, "Parallel runs (default: all cores)");
  sub->add_option("--threads", a->threads, "Threads of each simulated run (0: all cores; results do not depend on it)")
      ->capture_default_str();
  sub->add_option("--shard", a->shard, "K/N: run the K-th of N interleaved slices (merge them with `study merge`)");
  sub->add_option("--out", a->out, "Output folder (default: a new runs/study-<time>)");
  sub->add_flag("--keep-runs", a->keep_runs, "Keep every run's folder under runs/");
  sub->add_flag("--resume", a->resume, "Finish an interrupted study in --out (skips finished runs)");
  sub->add_flag("--no-progress", a->no_progress, "No progress bar");
  sub->footer("Writes runs.jsonl, runs.csv, summary.json, summary.md and study.json; see docs/studies.md.");
  auto loadPlugins = addPluginsOption(*sub);
  commands.push_back({sub, [a, loadPlugins]() {
                        loadPlugins();  // the runs of a study are threads of this process: they share them
                        return runStudyCommand(*a);
                      }});

  auto* merge = sub->add_subcommand("merge", "Combine the folders of a study's shards");
  merge->add_option("dirs", a->merge_dirs, "Shard folders")->required()->check(inputFolder());
  merge->add_option("--out", a->merge_out, "Output folder")->required();
  commands.push_back({merge, [a]() {
                        study::mergeStudies(a->merge_dirs, a->merge_out);
                        fmt::print("merged {} folders into {}/runs.csv, summary.json, summary.md\n",
                                   a->merge_dirs.size(), a->merge_out);
                        return 0;
                      }});
}

}  // namespace morepucks::cli
