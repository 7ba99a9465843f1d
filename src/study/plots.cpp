// SPDX-License-Identifier: GPL-3.0-or-later
// The study plots (see plots.hpp).
#include "morepucks/study/plots.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/chart.hpp"
#include "morepucks/log/line_reader.hpp"
#include "morepucks/study/summary.hpp"

namespace morepucks::study {
namespace fs = std::filesystem;

namespace {

using Series = std::map<std::string, std::vector<std::pair<double, double>>>;  // name -> (t, value)

Series readSeries(const std::string& path) {
  Series out;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    const auto a = line.find(',');
    const auto b = line.rfind(',');
    if (a == std::string::npos || a == b) {
      continue;
    }
    out[line.substr(a + 1, b - a - 1)].push_back({std::stod(line.substr(0, a)), std::stod(line.substr(b + 1))});
  }
  return out;
}

std::string pointName(const std::vector<GridAxis>& grid, const RunRecord& r) {
  std::string s = r.scenario;
  for (std::size_t a = 0; a < grid.size(); ++a) {
    s += fmt::format(" {}={}", grid[a].pointer.substr(grid[a].pointer.rfind('/') + 1), r.spec.values[a].dump());
  }
  return s;
}

double jitter(std::uint64_t seed) {
  return (static_cast<double>((seed * 2654435761ULL) % 1000ULL) / 1000.0 - 0.5) * 0.4;
}

std::size_t distributions(const fs::path& dir, const std::vector<GridAxis>& grid, const std::vector<RunRecord>& ok,
                          const std::set<std::string>& keys) {
  std::map<std::pair<std::size_t, int>, std::size_t> category;
  std::vector<std::string> names;
  for (const auto& r : ok) {
    if (category.emplace(std::make_pair(r.spec.point, r.spec.scenario), names.size()).second) {
      names.push_back(pointName(grid, r));
    }
  }
  fs::create_directories(dir);
  for (const auto& key : keys) {
    log::Chart chart{fmt::format("{}: every run", key), "", key, names, {{"runs", {}, {}, {}, {}, true}}};
    std::map<std::size_t, std::vector<double>> by;
    for (const auto& r : ok) {
      const auto it = r.metrics.find(key);
      if (it != r.metrics.end() && it->second) {
        const std::size_t c = category.at({r.spec.point, r.spec.scenario});
        chart.series[0].x.push_back(static_cast<double>(c) + jitter(r.spec.seed));
        chart.series[0].y.push_back(*it->second);
        by[c].push_back(*it->second);
      }
    }
    log::ChartSeries means{"mean", {}, {}, {}, {}, true};
    for (const auto& [c, v] : by) {
      const Stats s = describe(v);
      means.x.push_back(static_cast<double>(c));
      means.y.push_back(s.mean);
    }
    chart.series.push_back(means);
    log::writeChart((dir / (fileStem(key) + ".png")).string(), chart);
  }
  return keys.size();
}

std::size_t againstAxes(const fs::path& dir, const std::vector<GridAxis>& grid, const std::vector<RunRecord>& ok,
                        const std::set<std::string>& keys) {
  std::size_t written = 0;
  for (std::size_t a = 0; a < grid.size(); ++a) {
    const bool numeric = std::all_of(grid[a].values.begin(), grid[a].values.end(),
                                     [](const nlohmann::json& v) { return v.is_number(); });
    if (!numeric || grid[a].values.size() < 2) {
      continue;
    }
    const std::string axis = grid[a].pointer.substr(grid[a].pointer.rfind('/') + 1);
    fs::create_directories(dir / fileStem(axis));
    for (const auto& key : keys) {
      std::map<int, std::map<double, std::vector<double>>> by;  // scenario -> axis value -> values
      std::map<int, std::string> label;
      for (const auto& r : ok) {
        const auto it = r.metrics.find(key);
        if (it != r.metrics.end() && it->second) {
          by[r.spec.scenario][r.spec.values[a].get<double>()].push_back(*it->second);
          label[r.spec.scenario] = r.scenario;
        }
      }
      log::Chart chart{
          fmt::format("{} against {} (mean +/- std over the other axes and seeds)", key, axis), axis, key, {}, {}};
      for (const auto& [scenario, values] : by) {
        log::ChartSeries s{label[scenario], {}, {}, {}, {}, false};
        for (const auto& [x, v] : values) {
          const Stats st = describe(v);
          s.x.push_back(x);
          s.y.push_back(st.mean);
          s.band_low.push_back(st.mean - st.std.value_or(0.0));
          s.band_high.push_back(st.mean + st.std.value_or(0.0));
        }
        chart.series.push_back(std::move(s));
      }
      log::writeChart((dir / fileStem(axis) / (fileStem(key) + ".png")).string(), chart);
      ++written;
    }
  }
  return written;
}

std::size_t overTime(const fs::path& dir, const std::vector<GridAxis>& grid, const std::vector<RunRecord>& ok,
                     const std::string& series_dir) {
  // (point, name) -> scenario -> runs' series
  std::map<std::pair<std::size_t, std::string>, std::map<int, std::vector<std::vector<std::pair<double, double>>>>> all;
  std::map<std::pair<std::size_t, int>, std::string> label;
  for (const auto& r : ok) {
    const fs::path f = fs::path(series_dir) / (std::to_string(r.spec.index) + ".csv");
    if (!fs::exists(f)) {
      continue;
    }
    for (auto& [name, s] : readSeries(f.string())) {
      all[{r.spec.point, name}][r.spec.scenario].push_back(std::move(s));
    }
    label[{r.spec.point, r.spec.scenario}] = pointName(grid, r);
  }
  std::size_t written = 0;
  if (!all.empty()) {
    fs::create_directories(dir);
  }
  for (const auto& [key, by_scenario] : all) {
    log::Chart chart{fmt::format("{}: mean +/- std over the seeds", key.second), "t (s)", key.second, {}, {}};
    for (const auto& [scenario, runs] : by_scenario) {
      log::ChartSeries s{label[{key.first, scenario}], {}, {}, {}, {}, false};
      std::size_t n = runs.front().size();
      for (const auto& r : runs) {
        n = std::min(n, r.size());
      }
      for (std::size_t i = 0; i < n; ++i) {
        std::vector<double> v;
        for (const auto& r : runs) {
          v.push_back(r[i].second);
        }
        const Stats st = describe(v);
        s.x.push_back(runs.front()[i].first);
        s.y.push_back(st.mean);
        s.band_low.push_back(st.mean - st.std.value_or(0.0));
        s.band_high.push_back(st.mean + st.std.value_or(0.0));
      }
      chart.series.push_back(std::move(s));
    }
    log::writeChart((dir / fmt::format("{}-p{}.png", fileStem(key.second), key.first)).string(), chart);
    ++written;
  }
  return written;
}

}  // namespace

std::string fileStem(const std::string& name) {
  std::string s;
  for (char c : name) {
    s += (std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '.' || c == '-' || c == '_') ? c : '_';
  }
  return s;
}

void writeRunSeries(const std::string& diagnostics_csv, const std::string& series_csv, std::size_t max_ticks) {
  std::error_code ec;
  if (!fs::exists(diagnostics_csv, ec)) {
    return;  // a run without diagnostics has no series
  }
  log::LineReader in(diagnostics_csv);  // diagnostics.csv or diagnostics.csv.gz
  std::string line;
  in.next(line);
  std::map<double, std::map<std::string, std::pair<double, int>>> ticks;  // t -> name -> (sum, count)
  while (in.next(line)) {
    std::istringstream row(line);
    std::string t, robot, name, value;
    if (!std::getline(row, t, ',') || !std::getline(row, robot, ',') || !std::getline(row, name, ',') ||
        !std::getline(row, value)) {
      continue;
    }
    const double v = std::stod(value);
    if (std::isfinite(v)) {
      auto& acc = ticks[std::stod(t)][name];
      acc.first += v;
      acc.second += 1;
    }
  }
  if (ticks.empty()) {
    return;
  }
  const std::size_t every = std::max<std::size_t>(1, (ticks.size() + max_ticks - 1) / max_ticks);
  std::string text = "t,name,value\n";
  std::size_t k = 0;
  for (const auto& [t, names] : ticks) {
    if (k++ % every != 0) {
      continue;
    }
    for (const auto& [name, acc] : names) {
      text += fmt::format("{},{},{}\n", t, name, acc.first / acc.second);
    }
  }
  log::writeFileAtomically(series_csv, text);
}

std::size_t writeStudyPlots(const std::string& out_dir, const std::vector<GridAxis>& grid,
                            const std::vector<RunRecord>& records, const std::string& series_dir) {
  std::vector<RunRecord> ok;
  std::set<std::string> keys;
  for (const auto& r : records) {
    if (r.ok) {
      ok.push_back(r);
      for (const auto& [k, v] : r.metrics) {
        if (v) {
          keys.insert(k);
        }
      }
    }
  }
  std::sort(ok.begin(), ok.end(), [](const RunRecord& a, const RunRecord& b) { return a.spec.index < b.spec.index; });
  const fs::path plots = fs::path(out_dir) / "plots";
  std::size_t n = distributions(plots / "dist", grid, ok, keys);
  n += againstAxes(plots / "vs", grid, ok, keys);
  n += overTime(plots / "time", grid, ok, series_dir);
  return n;
}

}  // namespace morepucks::study
