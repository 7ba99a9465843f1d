// SPDX-License-Identifier: GPL-3.0-or-later
// Seeds, grid axes, the run list and shards of a study (see study_spec.hpp).
#include "morepucks/study/study_spec.hpp"

#include <algorithm>
#include <vector>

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
  for (std::uint64_t k = 0; k <= last - first; ++k) {  // (not s <= last: that never ends at the largest seed)
    seeds.push_back(first + k);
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

namespace {
/// checkAxis's walk; nlohmann's exceptions escape.
void checkPath(const GridAxis& axis, const nlohmann::json& scenario, const std::string& source) {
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
  // The tokens from the deepest existing value down, the first naming its member or element.
  const std::string rest = axis.pointer.substr(p.to_string().size() + 1);
  std::vector<std::string> tokens;
  for (std::size_t at = 0; at <= rest.size();) {
    const std::size_t slash = std::min(rest.find('/', at), rest.size());
    tokens.push_back(rest.substr(at, slash - at));
    at = slash + 1;
  }
  const auto index = [](const std::string& t) {
    return !t.empty() && t.find_first_not_of("0123456789") == std::string::npos;
  };
  if (deepest.is_array()) {
    // Into a list only at an element it has (a new index would grow it with nulls).
    const std::string& token = tokens.front();
    if (!index(token) || token.size() > 9 || (token.size() > 1 && token[0] == '0') ||
        std::stoul(token) >= deepest.size()) {
      throw InvalidArgument(fmt::format("--set {}: in {}, the list \"{}\" has no element \"{}\" (it has {})",
                                        axis.pointer, source, p.to_string(), token, deepest.size()));
    }
  }
  // What is created below is objects only: a number or "-" there would make a list of that size.
  for (std::size_t k = 1; k < tokens.size(); ++k) {
    if (index(tokens[k]) || tokens[k] == "-") {
      throw InvalidArgument(fmt::format("--set {}: in {}, \"{}\" does not exist and would be made a list", axis.pointer,
                                        source, tokens[k - 1]));
    }
  }
}

}  // namespace

void checkAxis(const GridAxis& axis, const nlohmann::json& scenario, const std::string& source) {
  try {
    checkPath(axis, scenario, source);
  } catch (const nlohmann::json::exception& e) {  // a token a list cannot take ("", "x" for an index)
    throw InvalidArgument(
        fmt::format("--set {}: in {}, the pointer cannot be followed ({})", axis.pointer, source, e.what()));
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
    try {
      scenario[nlohmann::json::json_pointer(axes[a].pointer)] = values[a];
    } catch (const nlohmann::json::exception& e) {
      throw InvalidArgument(
          fmt::format("--set {}: cannot be written into the scenario ({})", axes[a].pointer, e.what()));
    }
  }
  return scenario;
}

}  // namespace morepucks::study
