// SPDX-License-Identifier: GPL-3.0-or-later
// Plans of studies and their report (see plan.hpp).
#include "morepucks/study/plan.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <thread>

#include <fmt/format.h>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/model/json_reader.hpp"
#include "morepucks/study/plots.hpp"
#include "morepucks/study/summary.hpp"

namespace morepucks::study {
namespace fs = std::filesystem;

namespace {

std::string resolve(const std::string& base, const std::string& path) {
  return fs::path(path).is_absolute() ? path : (fs::path(base) / path).lexically_normal().string();
}

PlannedStudy readStudy(const JsonNode& n, const std::string& base) {
  n.expectObject({"name", "title", "text", "scenario", "experiment", "compare", "seeds", "grid", "metrics", "series"});
  PlannedStudy s;
  s.name = n.pathComponent("name", "");
  if (s.name.empty()) {
    n.at("name").fail("a folder name");
  }
  s.title = n.string("title", s.name);
  s.text = n.string("text", "");
  if (n.has("scenario") == n.has("experiment")) {
    n.failWith("give \"scenario\" (the simulator) or \"experiment\" (the simulated arena, in real time)");
  }
  s.options.experiments = n.has("experiment");
  const JsonNode scenario = n.at(s.options.experiments ? "experiment" : "scenario");
  s.options.scenario_path = resolve(base, scenario.asString());
  if (!fs::exists(s.options.scenario_path)) {
    scenario.failWith(fmt::format("no such file: {}", s.options.scenario_path));
  }
  if (auto c = n.find("compare")) {
    s.options.compare_path = resolve(base, c->asString());
    if (!fs::exists(*s.options.compare_path)) {
      c->failWith(fmt::format("no such file: {}", *s.options.compare_path));
    }
  }
  try {
    s.options.seeds = parseSeeds(n.string("seeds", "10"));
  } catch (const InvalidArgument& e) {
    n.at("seeds").failWith(e.what());
  }
  if (auto g = n.find("grid")) {
    g->expectObject();
    for (const auto& key : g->keys()) {
      const JsonNode values = g->at(key);
      values.elements(1);
      s.options.grid.push_back({key, std::vector<nlohmann::json>(values.raw().begin(), values.raw().end())});
    }
  }
  for (const auto& m : n.at("metrics").elements(1)) {
    s.metrics.push_back(m.asString());
  }
  if (auto se = n.find("series")) {
    for (const auto& m : se->elements()) {
      s.series.push_back(m.asString());
    }
  }
  return s;
}

/// The first line a shell command prints ("" when it fails).
std::string firstLine(const std::string& command) {
  std::string out;
  if (FILE* p = ::popen(command.c_str(), "r")) {
    char buf[64];
    while (std::fgets(buf, sizeof buf, p) != nullptr) {
      out += buf;
    }
    ::pclose(p);
  }
  out = out.substr(0, out.find('\n'));
  while (!out.empty() && out.back() == ' ') {
    out.pop_back();
  }
  return out;
}

/// The commit of the plan's checkout, "-dirty" with uncommitted changes to tracked files.
std::string gitCommit(const std::string& dir) {
  const std::string commit = firstLine(fmt::format("git -C '{}' rev-parse --short HEAD 2>/dev/null", dir));
  if (commit.empty()) {
    return "unknown";
  }
  const bool dirty =
      !firstLine(fmt::format("git -C '{}' status --porcelain --untracked-files=no 2>/dev/null", dir)).empty();
  return dirty ? commit + "-dirty" : commit;
}

std::string machine() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line;
  std::string model = "unknown CPU";
  while (std::getline(cpu, line)) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  return fmt::format("{}, {} cores", model, std::thread::hardware_concurrency());
}

std::string cell(const nlohmann::json& stats, const char* field) {
  const auto& v = stats.at(field);
  return v.is_null() ? "–" : fmt::format("{:.4g}", v.get<double>());
}

std::string pointLabel(const nlohmann::json& grid, const nlohmann::json& values) {
  std::string s;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    s += fmt::format("{}`{}` = {}", i == 0 ? "" : ", ", grid[i].get<std::string>(), values[i].dump());
  }
  return s.empty() ? std::string("–") : s;
}

std::string studyTables(const PlannedStudy& s, const nlohmann::json& summary) {
  std::string md =
      "| scenario | grid point | runs | failed | success | metric | mean ± std | median | p5 – p95 |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& p : summary.at("points")) {
    const std::string success =
        p.at("success_rate").is_null() ? "–" : fmt::format("{:.0f} %", 100.0 * p.at("success_rate").get<double>());
    for (const auto& m : s.metrics) {
      const auto& metrics = p.at("metrics");
      if (!metrics.contains(m)) {
        md += fmt::format("| {} | {} | {} | {} | {} | `{}` | null in every run | | |\n",
                          p.at("scenario").get<std::string>(), pointLabel(summary.at("grid"), p.at("values")),
                          p.at("runs").get<int>(), p.at("failed").get<int>(), success, m);
        continue;
      }
      const auto& st = metrics.at(m);
      md += fmt::format("| {} | {} | {} | {} | {} | `{}` | {} ± {} | {} | {} – {} |\n",
                        p.at("scenario").get<std::string>(), pointLabel(summary.at("grid"), p.at("values")),
                        p.at("runs").get<int>(), p.at("failed").get<int>(), success, m, cell(st, "mean"),
                        cell(st, "std"), cell(st, "median"), cell(st, "p5"), cell(st, "p95"));
    }
  }
  if (summary.contains("comparison")) {
    md +=
        "\nPaired, B − A:\n\n| grid point | metric | pairs | mean B − A | relative (of means) |\n| --- | --- | --- | "
        "--- | --- |\n";
    for (const auto& c : summary.at("comparison")) {
      for (const auto& m : s.metrics) {
        if (c.at("metrics").contains(m)) {
          const auto& d = c.at("metrics").at(m);
          md += fmt::format("| {} | `{}` | {} | {} | {} |\n", pointLabel(summary.at("grid"), c.at("values")), m,
                            d.at("pairs").get<int>(), cell(d.at("difference"), "mean"),
                            d.at("relative_of_means").is_null()
                                ? "–"
                                : fmt::format("{:+.1f} %", 100.0 * d.at("relative_of_means").get<double>()));
        }
      }
    }
  }
  return md;
}

std::string reportPath(const PlanOptions& o) {
  return o.report_path.empty() ? (fs::path(o.out_dir) / "report.md").string() : o.report_path;
}

/// Copies the plots the report shows next to it and returns their Markdown.
std::string studyFigures(const PlannedStudy& s, const PlanOptions& o) {
  const fs::path report = reportPath(o);
  const fs::path folder = report.parent_path() / report.stem() / s.name;
  const fs::path plots = fs::path(o.out_dir) / s.name / "plots";
  std::vector<fs::path> shown;
  for (const auto& m : s.metrics) {
    shown.push_back(plots / "dist" / (fileStem(m) + ".png"));
    for (const auto& a : s.options.grid) {
      shown.push_back(plots / "vs" / fileStem(a.pointer.substr(a.pointer.rfind('/') + 1)) / (fileStem(m) + ".png"));
    }
  }
  for (const auto& d : s.series) {
    for (std::size_t p = 0; fs::exists(plots / "time" / fmt::format("{}-p{}.png", fileStem(d), p)); ++p) {
      shown.push_back(plots / "time" / fmt::format("{}-p{}.png", fileStem(d), p));
    }
  }
  std::string md;
  std::error_code ec;
  fs::remove_all(folder, ec);
  for (const auto& f : shown) {
    if (!fs::exists(f)) {
      continue;
    }
    const fs::path to = folder / fs::relative(f, plots);
    fs::create_directories(to.parent_path());
    fs::copy_file(f, to, fs::copy_options::overwrite_existing);
    md += fmt::format("![{}]({})\n", fs::relative(f, plots).string(), fs::relative(to, report.parent_path()).string());
  }
  return md.empty() ? md : md + "\n";
}

}  // namespace

Plan loadPlan(const std::string& path) {
  return parsePlan(JsonDocument::loadFile(path), fs::path(path).parent_path().string());
}

Plan parsePlan(const JsonDocument& doc, const std::string& base) {
  const JsonNode root = doc.root();
  root.expectObject({"title", "intro", "studies"});
  Plan plan;
  plan.source = doc.source();
  plan.title = root.string("title", "Studies");
  plan.intro = root.string("intro", "");
  for (const auto& s : root.at("studies").elements(1)) {
    plan.studies.push_back(readStudy(s, base));
    for (std::size_t k = 0; k + 1 < plan.studies.size(); ++k) {
      if (plan.studies[k].name == plan.studies.back().name) {
        s.at("name").failWith(fmt::format("study name \"{}\" is used twice", plan.studies.back().name));
      }
    }
  }
  return plan;
}

bool runPlan(const Plan& plan, const PlanOptions& o) {
  fs::create_directories(o.out_dir);
  for (const auto& s : plan.studies) {
    StudyOptions so = s.options;
    so.out_dir = (fs::path(o.out_dir) / s.name).string();
    so.jobs = o.jobs;
    so.threads_per_run = o.threads_per_run;
    so.progress = o.progress;
    so.interrupt = o.interrupt;
    so.resume = fs::exists(fs::path(so.out_dir) / "study.json");
    if (runStudy(so).interrupted) {
      return false;
    }
  }
  log::writeFileAtomically(reportPath(o), planReport(plan, o));
  return true;
}

std::string planReport(const Plan& plan, const PlanOptions& o) {
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  std::string md = fmt::format("# {}\n\n", plan.title);
  md += fmt::format(
      "Generated by `{}` on {}, commit {}, on {}. Do not edit by hand: change the plan ({}) "
      "or the code and run the command again.\n\n",
      o.command, date, gitCommit(fs::path(plan.source).parent_path().string()), machine(),
      fs::path(plan.source).filename().string());
  if (!plan.intro.empty()) {
    md += plan.intro + "\n\n";
  }
  for (const auto& s : plan.studies) {
    md += fmt::format("## {}\n\n", s.title);
    if (!s.text.empty()) {
      md += s.text + "\n\n";
    }
    md += fmt::format("{} `{}`{}, seeds {}–{} ({} per grid point).\n\n",
                      s.options.experiments ? "Experiment on the simulated arena, in real time," : "Scenario",
                      fs::path(s.options.scenario_path).filename().string(),
                      s.options.compare_path
                          ? fmt::format(" against `{}`", fs::path(*s.options.compare_path).filename().string())
                          : std::string(),
                      s.options.seeds.front(), s.options.seeds.back(), s.options.seeds.size());
    const auto summary = JsonDocument::loadFile((fs::path(o.out_dir) / s.name / "summary.json").string()).root().raw();
    md += studyTables(s, summary) + "\n";
    md += studyFigures(s, o);
  }
  return md;
}

}  // namespace morepucks::study
