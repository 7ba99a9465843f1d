// SPDX-License-Identifier: GPL-3.0-or-later
// What a batch study runs: the seeds, the parameter grid (JSON pointers into the scenario and the
// values each takes), the optional paired comparison scenario, and the list of runs they span, in
// a fixed order that neither --jobs nor sharding changes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace morepucks::study {

/// One --set option: a JSON pointer into the scenario and the values it takes.
struct GridAxis {
  std::string pointer;
  std::vector<nlohmann::json> values;
};

/// "A-B" (inclusive) or "N" (1..N). @throws InvalidArgument naming the text
std::vector<std::uint64_t> parseSeeds(const std::string& text);
/// "POINTER=JSON-ARRAY", e.g. "/defaults/controller/params/gain_1_s=[0.2,0.5]". @throws InvalidArgument
GridAxis parseSet(const std::string& text);
/// Checks that the pointer leads through objects (missing ones are created when the value is set;
/// a misspelt field is caught by the scenario reader, see runStudy). @throws InvalidArgument naming
/// the option, the pointer and the file
void checkAxis(const GridAxis& axis, const nlohmann::json& scenario, const std::string& source);

/// One run: a scenario (0: the study's, 1: the --compare one), a grid point and a seed.
struct RunSpec {
  std::size_t index = 0;  ///< position in the study's run order
  int scenario = 0;
  std::size_t point = 0;               ///< index into gridPoints()
  std::vector<nlohmann::json> values;  ///< one per axis
  std::uint64_t seed = 0;
};

/// The Cartesian product of the axes, first axis slowest; one empty point without axes.
std::vector<std::vector<nlohmann::json>> gridPoints(const std::vector<GridAxis>& axes);
/// Every run, ordered by grid point, then seed, then scenario (so a pair is adjacent).
std::vector<RunSpec> enumerateRuns(const std::vector<GridAxis>& axes, const std::vector<std::uint64_t>& seeds,
                                   int scenarios);
/// "K/N" (1 <= K <= N). @throws InvalidArgument
std::pair<int, int> parseShard(const std::string& text);
/// The K-th of N interleaved slices: runs whose index % N == K - 1.
std::vector<RunSpec> shardOf(const std::vector<RunSpec>& runs, std::pair<int, int> shard);

/// The scenario document with the run's grid values written at their pointers.
nlohmann::json applyPoint(nlohmann::json scenario, const std::vector<GridAxis>& axes,
                          const std::vector<nlohmann::json>& values);

}  // namespace morepucks::study
