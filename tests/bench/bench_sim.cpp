// SPDX-License-Identifier: GPL-3.0-or-later
// Simulation speed: one benchmark iteration is one simulated second (1000 physics steps of 1 ms)
// of N e-pucks running consensus_rendezvous. Reported counters: real-time factor, physics steps per
// wall second, wall time per robot-step. Results in docs/benchmarks.md.
#include <benchmark/benchmark.h>

#include "morepucks/sim/benchmark_scenarios.hpp"
#include "morepucks/sim/simulator.hpp"

namespace {

void runSimulatedSeconds(benchmark::State& state, double control_period_s) {
  const auto n = static_cast<std::size_t>(state.range(0));
  morepucks::sim::Simulator sim(morepucks::sim::benchmarkScenario(n, control_period_s, 86400.0));
  sim.runUntil(1.0);  // warm-up: past the start transients
  double simulated = 0.0;
  for (auto _ : state) {
    const double t0 = sim.time_s();
    sim.runUntil(t0 + 1.0);
    simulated += sim.time_s() - t0;
  }
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["steps_per_s"] = benchmark::Counter(simulated * 1000.0, benchmark::Counter::kIsRate);
  state.counters["robot_steps_per_s"] =
      benchmark::Counter(simulated * 1000.0 * static_cast<double>(n), benchmark::Counter::kIsRate);
}

void BM_Sim_Control20Hz(benchmark::State& state) {
  runSimulatedSeconds(state, 0.05);
}
void BM_Sim_ControlEveryStep(benchmark::State& state) {
  runSimulatedSeconds(state, 0.001);
}

BENCHMARK(BM_Sim_Control20Hz)->Arg(8)->Arg(32)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim_ControlEveryStep)->Arg(8)->Arg(32)->Arg(128)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
