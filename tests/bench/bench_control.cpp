// SPDX-License-Identifier: GPL-3.0-or-later
// The safety filter's cost: one robot's filter per control tick with 4, 16 and 64 perceived
// neighbours (one core), in a loose crowd and in a tight hexagonal pack, and
// config/scenarios/safety/dense-random-16.json simulated with the filter and without it in the same run, for its share
// of the run. Results in docs/benchmarks.md.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <benchmark/benchmark.h>

#include "morepucks/control/safety_filter.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/simulator.hpp"

namespace {

using namespace morepucks;

/// A robot at the arena's centre heading to a goal 0.5 m away, with `n` neighbours 0.12 to 0.6 m
/// around it: the nearest ones bind, as in a crowd.
control::ControlInput crowd(std::size_t n) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ur(0.12, 0.6);
  std::uniform_real_distribution<double> ua(-3.14159, 3.14159);
  control::ControlInput in;
  in.self = RobotId{0};
  in.pose = {1.0, 0.75, 0.0};
  static const Arena arena;
  in.arena = &arena;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = ur(rng);
    const double a = ua(rng);
    in.neighbours.push_back(
        {RobotId{static_cast<int>(k) + 1}, {1.0 + r * std::cos(a), 0.75 + r * std::sin(a), 0.0}, {}, 0.0, r});
  }
  return in;
}

/// The same robot in a hexagonal pack 0.12 m apart (bodies 0.05 m apart, inside the barriers'
/// reach), its `n` nearest neighbours, heading into the pack: many constraints bind at once.
control::ControlInput packed(std::size_t n) {
  control::ControlInput in;
  in.self = RobotId{0};
  in.pose = {1.0, 0.75, 0.0};
  static const Arena arena;
  in.arena = &arena;
  std::vector<Vec2> lattice;
  for (int i = -6; i <= 6; ++i) {
    for (int j = -6; j <= 6; ++j) {
      const Vec2 q{0.12 * (i + 0.5 * j), 0.12 * 0.8660254 * j};
      if (i != 0 || j != 0) lattice.push_back(q);
    }
  }
  std::sort(lattice.begin(), lattice.end(), [](Vec2 a, Vec2 b) { return norm(a) < norm(b); });
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 q = in.pose.position() + lattice[k];
    in.neighbours.push_back({RobotId{static_cast<int>(k) + 1}, {q.x, q.y, 0.0}, {}, 0.0, norm(lattice[k])});
  }
  return in;
}

void runFilter(benchmark::State& state, const control::ControlInput& in) {
  control::SafetyFilterConfig c;
  c.enabled = true;
  control::ModelConfig m;
  m.kind = control::ModelKind::single_integrator;
  m.max_speed_m_s = 0.1;
  const control::SafetyFilter filter(c, m);
  std::size_t active = 0;
  for (auto _ : state) {
    const control::FilterOutcome f = filter.apply(control::Command::velocity({0.1, 0.0}), in);
    active += f.active ? 1 : 0;
    benchmark::DoNotOptimize(f);
  }
  state.counters["active"] = static_cast<double>(active) / static_cast<double>(state.iterations());
}

void BM_SafetyFilterPacked(benchmark::State& state) {
  runFilter(state, packed(static_cast<std::size_t>(state.range(0))));
}

void BM_SafetyFilter(benchmark::State& state) {
  runFilter(state, crowd(static_cast<std::size_t>(state.range(0))));
}

std::string denseRandom16() {
  std::ifstream in(MOREPUCKS_CONFIG_DIR "/scenarios/safety/dense-random-16.json");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// One iteration: 10 simulated seconds of dense-random-16, the filter on (arg 1) or off (arg 0).
void BM_DenseRandom16(benchmark::State& state) {
  sim::Scenario s = sim::parseScenario(denseRandom16(), "dense-random-16.json");
  s.safety_filter.enabled = state.range(0) != 0;
  s.duration_s = 1e6;
  for (auto _ : state) {
    state.PauseTiming();
    sim::Simulator sim(s);
    state.ResumeTiming();
    sim.runUntil(10.0);
    benchmark::DoNotOptimize(sim.time_s());
  }
  state.counters["control_ticks"] = 200;
}

BENCHMARK(BM_SafetyFilter)->Arg(4)->Arg(16)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SafetyFilterPacked)->Arg(4)->Arg(16)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DenseRandom16)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
