// SPDX-License-Identifier: GPL-3.0-or-later
// Seeds, grid axes, the run list and shards of a study (see study_spec.hpp).
#include "morepucks/study/study_spec.hpp"

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::study {
namespace {

std::uint64_t parseCount(const std::string& text, const std::string& whole) {
  std::size_t used = 0;
  unsigned long long v = 0;
  try {
    v = std::stoull(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || text[0] == '-' || text[0] == '+') {
    throw InvalidArgument(fmt::format("--seeds {}: expected A-B (inclusive) or N (1..N)", whole));
  }
  return v;
}

}  // namespace

std::vector<std::uint64_t> parseSeeds(const std::string& text) {
  const auto dash = text.find('-');
  const std::uint64_t first = dash == std::string::npos ? 1 : parseCount(text.substr(0, dash), text);
  const std::uint64_t last =
      dash == std::string::npos ? parseCount(text, text) : parseCount(text.substr(dash + 1), text);
  if (last < first || last - first >= 1000000) {
    throw InvalidArgument(fmt::format("--seeds {}: expected a non-empty range of at most 1000000 seeds", text));
  }
  std::vector<std::uint64_t> seeds;
  for (std::uint64_t s = first; s <= last; ++s) {
    seeds.push_back(s);
  }
  return seeds;
}

GridAxis parseSet(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InvalidArgument(fmt::format("--set {}: expected POINTER=[values], e.g. /seed=[1,2]", text));
  }
  GridAxis axis;
  axis.pointer = text.substr(0, eq);
  try {
    (void)nlohmann::json::json_pointer(axis.pointer);
  } catch (const nlohmann::json::exception& e) {
    throw InvalidArgument(fmt::format("--set {}: \"{}\" is not a JSON pointer ({})", text, axis.pointer, e.what()));
  }
  nlohmann::json values;
  try {
    values = nlohmann::json::parse(text.substr(eq + 1));
  } catch (const nlohmann::json::exception&) {
    throw InvalidArgument(fmt::format("--set {}: the values are not JSON (give an array: [0.2, 0.5])", text));
  }
  if (!values.is_array() || values.empty()) {
    throw InvalidArgument(fmt::format("--set {}: the values must be a non-empty JSON array", text));
  }
  axis.values.assign(values.begin(), values.end());
  return axis;
}

void checkAxis(const GridAxis& axis, const nlohmann::json& scenario, const std::string& source) {
  nlohmann::json::json_pointer p(axis.pointer);
  if (p.empty()) {
    throw InvalidArgument(fmt::format("--set {}: the pointer names the whole scenario", axis.pointer));
  }
  // Missing objects on the way are created (a parameter the scenario leaves at its default), but
  // not below a number or a string.
  for (p = p.parent_pointer(); !p.empty() && !scenario.contains(p); p = p.parent_pointer()) {
  }
  const nlohmann::json& deepest = scenario.at(p);
  if (!deepest.is_object() && !deepest.is_array()) {
    throw InvalidArgument(fmt::format("--set {}: in {}, \"{}\" is a {}, not an object", axis.pointer, source,
                                      p.to_string(), deepest.type_name()));
  }
}

std::vector<std::vector<nlohmann::json>> gridPoints(const std::vector<GridAxis>& axes) {
  std::vector<std::vector<nlohmann::json>> points{{}};
  for (const GridAxis& axis : axes) {
    std::vector<std::vector<nlohmann::json>> next;
    for (const auto& p : points) {
      for (const auto& v : axis.values) {
        next.push_back(p);
        next.back().push_back(v);
      }
    }
    points = std::move(next);
  }
  return points;
}

std::vector<RunSpec> enumerateRuns(const std::vector<GridAxis>& axes, const std::vector<std::uint64_t>& seeds,
                                   int scenarios) {
  std::vector<RunSpec> runs;
  const auto points = gridPoints(axes);
  for (std::size_t p = 0; p < points.size(); ++p) {
    for (std::uint64_t seed : seeds) {
      for (int s = 0; s < scenarios; ++s) {
        runs.push_back({runs.size(), s, p, points[p], seed});
      }
    }
  }
  return runs;
}

std::pair<int, int> parseShard(const std::string& text) {
  const auto slash = text.find('/');
  int k = 0;
  int n = 0;
  try {
    std::size_t a = 0;
    std::size_t b = 0;
    k = std::stoi(text.substr(0, slash), &a);
    n = std::stoi(text.substr(slash + 1), &b);
    if (slash == std::string::npos || a != slash || b != text.size() - slash - 1) {
      k = 0;
    }
  } catch (const std::exception&) {
    k = 0;
  }
  if (k < 1 || n < 1 || k > n) {
    throw InvalidArgument(fmt::format("--shard {}: expected K/N with 1 <= K <= N", text));
  }
  return {k, n};
}

std::vector<RunSpec> shardOf(const std::vector<RunSpec>& runs, std::pair<int, int> shard) {
  std::vector<RunSpec> out;
  for (const RunSpec& r : runs) {
    if (static_cast<int>(r.index % static_cast<std::size_t>(shard.second)) == shard.first - 1) {
      out.push_back(r);
    }
  }
  return out;
}

nlohmann::json applyPoint(nlohmann::json scenario, const std::vector<GridAxis>& axes,
                          const std::vector<nlohmann::json>& values) {
  for (std::size_t a = 0; a < axes.size(); ++a) {
    scenario[nlohmann::json::json_pointer(axes[a].pointer)] = values[a];
  }
  return scenario;
}

}  // namespace morepucks::study
