// SPDX-License-Identifier: GPL-3.0-or-later
// Distributions, success rates, paired differences and their Markdown tables (see summary.hpp).
#include "morepucks/study/summary.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::study {
namespace {

double percentile(const std::vector<double>& sorted, double p) {
  const double pos = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - static_cast<double>(lo));
}

nlohmann::json optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

/// Values of every metric over the records, by key (nulls left out).
std::map<std::string, std::vector<double>> samples(const std::vector<const RunRecord*>& records) {
  std::map<std::string, std::vector<double>> out;
  for (const RunRecord* r : records) {
    for (const auto& [k, v] : r->metrics) {
      if (v && std::isfinite(*v)) {
        out[k].push_back(*v);
      }
    }
  }
  return out;
}

nlohmann::json pointSummary(const std::vector<const RunRecord*>& runs) {
  std::size_t failed = 0;
  std::size_t judged = 0;
  std::size_t succeeded = 0;
  std::vector<const RunRecord*> ok;
  for (const RunRecord* r : runs) {
    failed += r->ok ? 0 : 1;
    if (r->ok) {
      ok.push_back(r);
    }
    if (r->success) {
      ++judged;
      succeeded += *r->success ? 1 : 0;
    }
  }
  nlohmann::json metrics = nlohmann::json::object();
  for (const auto& [k, v] : samples(ok)) {
    metrics[k] = toJson(describe(v));
  }
  return {{"values", runs.front()->spec.values},
          {"scenario", runs.front()->scenario},
          {"runs", runs.size()},
          {"failed", failed},
          {"success_rate", judged == 0 ? nlohmann::json(nullptr)
                                       : nlohmann::json(static_cast<double>(succeeded) / static_cast<double>(judged))},
          {"metrics", metrics}};
}

nlohmann::json pairedSummary(const std::vector<std::pair<const RunRecord*, const RunRecord*>>& pairs) {
  std::set<std::string> keys;
  for (const auto& [a, b] : pairs) {
    for (const auto& [k, v] : a->metrics) {
      keys.insert(k);
    }
  }
  nlohmann::json metrics = nlohmann::json::object();
  for (const auto& k : keys) {
    std::vector<double> diff, ratio, va, vb;
    for (const auto& [a, b] : pairs) {
      const auto ia = a->metrics.find(k);
      const auto ib = b->metrics.find(k);
      if (ia == a->metrics.end() || ib == b->metrics.end() || !ia->second || !ib->second) {
        continue;
      }
      const double x = *ia->second;
      const double y = *ib->second;
      diff.push_back(y - x);
      va.push_back(x);
      vb.push_back(y);
      if (x != 0.0) {
        ratio.push_back((y - x) / x);
      }
    }
    if (diff.empty()) {
      continue;
    }
    const double mean_a = std::accumulate(va.begin(), va.end(), 0.0) / static_cast<double>(va.size());
    const double mean_b = std::accumulate(vb.begin(), vb.end(), 0.0) / static_cast<double>(vb.size());
    metrics[k] = {
        {"pairs", diff.size()},
        {"difference", toJson(describe(diff))},
        {"relative_mean_of_ratios", ratio.empty() ? nlohmann::json(nullptr)
                                                  : nlohmann::json(std::accumulate(ratio.begin(), ratio.end(), 0.0) /
                                                                   static_cast<double>(ratio.size()))},
        {"relative_of_means", mean_a != 0.0 ? nlohmann::json((mean_b - mean_a) / mean_a) : nlohmann::json(nullptr)}};
  }
  return metrics;
}

std::string cell(const nlohmann::json& v) {
  return v.is_null() ? "–" : fmt::format("{:.4g}", v.get<double>());
}

}  // namespace

Stats describe(std::vector<double> v) {
  if (v.empty()) {
    throw InvalidArgument("describe: no values");
  }
  std::sort(v.begin(), v.end());
  Stats s;
  s.n = v.size();
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(s.n);
  if (s.n >= 2) {
    double ss = 0.0;
    for (double x : v) {
      ss += (x - s.mean) * (x - s.mean);
    }
    s.std = std::sqrt(ss / static_cast<double>(s.n - 1));
  }
  s.median = percentile(v, 0.5);
  s.min = v.front();
  s.max = v.back();
  s.p5 = percentile(v, 0.05);
  s.p95 = percentile(v, 0.95);
  return s;
}

nlohmann::json toJson(const Stats& s) {
  return {{"n", s.n},           {"mean", s.mean}, {"std", optional(s.std)},
          {"median", s.median}, {"min", s.min},   {"max", s.max},
          {"p5", s.p5},         {"p95", s.p95}};
}

nlohmann::json summarize(const std::vector<GridAxis>& grid, const std::vector<RunRecord>& records) {
  std::map<std::pair<std::size_t, int>, std::vector<const RunRecord*>> by_point;
  std::map<std::pair<std::size_t, std::uint64_t>, std::pair<const RunRecord*, const RunRecord*>> by_pair;
  bool compared = false;
  for (const RunRecord& r : records) {
    by_point[{r.spec.point, r.spec.scenario}].push_back(&r);
    auto& pair = by_pair[{r.spec.point, r.spec.seed}];
    (r.spec.scenario == 0 ? pair.first : pair.second) = &r;
    compared = compared || r.spec.scenario == 1;
  }
  nlohmann::json pointers = nlohmann::json::array();
  for (const auto& a : grid) {
    pointers.push_back(a.pointer);
  }
  nlohmann::json points = nlohmann::json::array();
  for (const auto& [key, runs] : by_point) {
    points.push_back(pointSummary(runs));
  }
  nlohmann::json out{{"grid", pointers}, {"points", points}};
  if (compared) {
    std::map<std::size_t, std::vector<std::pair<const RunRecord*, const RunRecord*>>> pairs;
    std::map<std::size_t, nlohmann::json> values;
    for (const auto& [key, pair] : by_pair) {
      if (pair.first != nullptr && pair.second != nullptr && pair.first->ok && pair.second->ok) {
        pairs[key.first].push_back(pair);
        values[key.first] = pair.first->spec.values;
      }
    }
    nlohmann::json comparison = nlohmann::json::array();
    for (const auto& [point, list] : pairs) {
      comparison.push_back({{"values", values[point]}, {"metrics", pairedSummary(list)}});
    }
    out["comparison"] = comparison;
  }
  return out;
}

std::string summaryMarkdown(const nlohmann::json& summary) {
  std::string md;
  const auto& grid = summary.at("grid");
  const auto label = [&](const nlohmann::json& values) {
    std::string s;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      s += fmt::format("{}`{}` = {}", i == 0 ? "" : ", ", grid[i].get<std::string>(), values[i].dump());
    }
    return s.empty() ? std::string("all runs") : s;
  };
  for (const auto& p : summary.at("points")) {
    md += fmt::format("### {} — {}\n\n", p.at("scenario").get<std::string>(), label(p.at("values")));
    md += fmt::format(
        "{} runs, {} failed, success rate {}\n\n", p.at("runs").get<std::size_t>(), p.at("failed").get<std::size_t>(),
        p.at("success_rate").is_null() ? "– (no criterion)"
                                       : fmt::format("{:.0f} %", 100.0 * p.at("success_rate").get<double>()));
    md +=
        "| metric | n | mean | std | median | min | max | p5 | p95 |\n| --- | --- | --- | --- | --- | --- | --- | --- "
        "| --- |\n";
    for (const auto& [k, s] : p.at("metrics").items()) {
      md += fmt::format("| `{}` | {} | {} | {} | {} | {} | {} | {} | {} |\n", k, s.at("n").get<std::size_t>(),
                        cell(s.at("mean")), cell(s.at("std")), cell(s.at("median")), cell(s.at("min")),
                        cell(s.at("max")), cell(s.at("p5")), cell(s.at("p95")));
    }
    md += "\n";
  }
  if (summary.contains("comparison")) {
    for (const auto& c : summary.at("comparison")) {
      md += fmt::format("### Paired comparison (B − A) — {}\n\n", label(c.at("values")));
      md +=
          "| metric | pairs | mean B − A | std | median | relative (mean of ratios) | relative (of means) |\n"
          "| --- | --- | --- | --- | --- | --- | --- |\n";
      for (const auto& [k, d] : c.at("metrics").items()) {
        const auto& s = d.at("difference");
        md += fmt::format("| `{}` | {} | {} | {} | {} | {} | {} |\n", k, d.at("pairs").get<std::size_t>(),
                          cell(s.at("mean")), cell(s.at("std")), cell(s.at("median")),
                          cell(d.at("relative_mean_of_ratios")), cell(d.at("relative_of_means")));
      }
      md += "\n";
    }
  }
  return md;
}

}  // namespace morepucks::study
