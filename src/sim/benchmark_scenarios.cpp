// SPDX-License-Identifier: GPL-3.0-or-later
// The simulation benchmark's scenario: a constant-density group of e-pucks running rendezvous.
#include "morepucks/sim/benchmark_scenarios.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace morepucks::sim {

namespace {
constexpr double kBaseRobots = 8.0;
constexpr double kBaseWidth_m = 2.0;
constexpr double kBaseHeight_m = 1.5;
constexpr double kMargin_m = 0.1;
}  // namespace

BenchmarkArenaSize benchmarkArenaSize(std::size_t robots) {
  const double scale = std::sqrt(static_cast<double>(std::max<std::size_t>(robots, 1)) / kBaseRobots);
  return {kBaseWidth_m * scale, kBaseHeight_m * scale};
}

Scenario benchmarkScenario(std::size_t robots, double control_period_s, double duration_s, std::uint64_t seed) {
  const BenchmarkArenaSize arena = benchmarkArenaSize(robots);
  // Keep the starts feasible whatever the count: separation shrinks if the area per robot does.
  const double area_per_robot_m2 =
      (arena.width_m - 2.0 * kMargin_m) * (arena.height_m - 2.0 * kMargin_m) / static_cast<double>(robots);
  const double sep = std::min(0.25, 0.56 * std::sqrt(area_per_robot_m2));
  const std::string text = fmt::format(
      R"({{"name": "bench-{n}", "duration_s": {d}, "dt_s": 0.001, "control_period_s": {c}, "log_period_s": 0.05,
          "seed": {s}, "arena": {{"width_m": {w}, "height_m": {h}}}, "channel": {{"sensing_range_m": 0.3}},
          "defaults": {{"model": {{"type": "epuck"}}, "controller": {{"name": "consensus_rendezvous"}}}},
          "random_start": {{"count": {n}, "min_separation_m": {sep}, "margin_m": {m}}}}})",
      fmt::arg("n", robots), fmt::arg("d", duration_s), fmt::arg("c", control_period_s), fmt::arg("s", seed),
      fmt::arg("w", arena.width_m), fmt::arg("h", arena.height_m), fmt::arg("sep", sep), fmt::arg("m", kMargin_m));
  return parseScenario(text, fmt::format("<benchmark scenario, {} robots>", robots));
}

}  // namespace morepucks::sim
