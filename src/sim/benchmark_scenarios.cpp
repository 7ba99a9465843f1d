// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/benchmark_scenarios.hpp"

#include <cmath>

#include <fmt/format.h>

namespace morepucks::sim {

Scenario benchmarkScenario(std::size_t robots, double control_period_s, double duration_s, std::uint64_t seed) {
  // Keep the starts feasible whatever the count: separation shrinks with density.
  const double sep = std::min(0.25, 0.8 * std::sqrt(1.6 * 1.1 / static_cast<double>(robots)) * 0.7);
  const std::string text = fmt::format(
      R"({{"name": "bench-{n}", "duration_s": {d}, "dt_s": 0.001, "control_period_s": {c}, "log_period_s": 0.05,
          "seed": {s}, "channel": {{"sensing_range_m": 0.8}},
          "defaults": {{"model": {{"type": "epuck"}}, "controller": {{"name": "consensus_rendezvous"}}}},
          "random_start": {{"count": {n}, "min_separation_m": {sep}, "margin_m": 0.1}}}})",
      fmt::arg("n", robots), fmt::arg("d", duration_s), fmt::arg("c", control_period_s), fmt::arg("s", seed),
      fmt::arg("sep", sep));
  return parseScenario(text, fmt::format("<benchmark scenario, {} robots>", robots));
}

}  // namespace morepucks::sim
