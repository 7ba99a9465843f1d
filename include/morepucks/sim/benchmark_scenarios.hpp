// SPDX-License-Identifier: GPL-3.0-or-later
// The scenario the simulation benchmarks run (`morepucks-cli bench sim`, bench_sim).
#pragma once

#include <cstddef>
#include <cstdint>

#include "morepucks/sim/scenario.hpp"

namespace morepucks::sim {

/// Width and height of the benchmark arena for `robots` robots: the 2.0 m x 1.5 m arena scaled so
/// that the density stays that of 8 robots in it (same aspect ratio; exactly 2.0 m x 1.5 m for 8).
struct BenchmarkArenaSize {
  double width_m;
  double height_m;
};
BenchmarkArenaSize benchmarkArenaSize(std::size_t robots);

/// `robots` e-pucks at random starts in the arena of benchmarkArenaSize, consensus_rendezvous over a
/// 0.3 m sensing (and communication) range, 1 ms physics step, control every `control_period_s`,
/// collisions on.
Scenario benchmarkScenario(std::size_t robots, double control_period_s, double duration_s, std::uint64_t seed = 1);

}  // namespace morepucks::sim
