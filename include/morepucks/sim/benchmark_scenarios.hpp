// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <cstdint>

#include "morepucks/sim/scenario.hpp"

namespace morepucks::sim {

/// The scenario simulation benchmarks use: `robots` e-pucks at random starts in the 2.0 m x 1.5 m
/// arena, consensus_rendezvous over a 0.8 m sensing range, 1 ms physics step, control every
/// `control_period_s`, collisions on.
Scenario benchmarkScenario(std::size_t robots, double control_period_s, double duration_s, std::uint64_t seed = 1);

}  // namespace morepucks::sim
