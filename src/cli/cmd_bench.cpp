// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli bench sim [--robots 8,32,128] [--seconds S] [--product] [--json FILE]
// Simulation speed: steps per second, real-time factor and cost per robot-step for several group
// sizes at one density (sim::benchmarkScenario grows the arena with N), with controllers at 20 Hz
// (the lab's rate) and at every 1 ms step (worst case); with --product, the 20 Hz rows also run the
// same scenario through the product path, `simulate`'s SimRunner with its logs, diagnostics,
// metrics and plot (into a temporary folder), in the same run.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/sim/benchmark_scenarios.hpp"
#include "morepucks/sim/sim_runner.hpp"
#include "morepucks/sim/simulator.hpp"

#include "commands.hpp"

namespace morepucks::cli {

namespace {

struct BenchArgs {
  std::vector<std::size_t> robots{8, 32, 128};
  double seconds = 20.0;
  std::string json;
  bool product = false;
  std::size_t threads = 1;
};

struct Sample {
  double steps_per_s;
  double rtf;
  double ns_per_step;
};

Sample measure(std::size_t n, double control_period_s, double seconds, std::size_t threads) {
  sim::Simulator warm(sim::benchmarkScenario(n, control_period_s, 1.0), threads);
  warm.runUntil(1.0);
  sim::Simulator s(sim::benchmarkScenario(n, control_period_s, seconds), threads);
  const auto t0 = std::chrono::steady_clock::now();
  while (!s.finished()) {
    s.step();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double steps = static_cast<double>(s.steps());
  return {steps / wall, s.time_s() / wall, wall * 1e9 / steps};
}

/// The product path on the same scenario: runSimulation with every output, into a temporary
/// folder removed afterwards; the wall time is the run's own (metrics.json's), outputs included.
Sample measureProduct(std::size_t n, double control_period_s, double seconds, std::size_t threads) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / fmt::format("morepucks-bench-{}-{}", ::getpid(), n);
  sim::SimulationOptions o;
  o.out_dir = dir.string();
  o.progress = false;
  o.console_log = false;
  o.overwrite = true;
  o.threads = threads;
  const log::RunMetrics m = runSimulation(sim::benchmarkScenario(n, control_period_s, seconds), o);
  std::error_code ec;
  fs::remove_all(dir, ec);
  const double wall = m.simulator->wall_time_s;
  const double steps = static_cast<double>(m.simulator->steps);
  return {steps / wall, m.duration_s / wall, wall * 1e9 / steps};
}

}  // namespace

void addBenchCommand(CLI::App& app, CommandList& commands) {
  auto* bench = app.add_subcommand("bench", "Measure performance (see docs/benchmarks.md)");
  auto* simb = bench->add_subcommand("sim", "Simulation speed for several group sizes at constant density");
  bench->require_subcommand(1);
  auto a = std::make_shared<BenchArgs>();
  simb->add_option("--robots", a->robots, "Group sizes")->delimiter(',')->capture_default_str();
  simb->add_option("--seconds", a->seconds, "Simulated seconds per measurement")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  simb->add_option("--json", a->json, "Also write the results as JSON");
  simb->add_option("--threads", a->threads, "Cores each measurement uses (0: all)")->capture_default_str();
  simb->add_flag("--product", a->product,
                 "Also run the 20 Hz rows through simulate's path (logs, diagnostics, metrics, plot) in the same run");
  commands.push_back(
      {simb, [a]() {
         nlohmann::json out = nlohmann::json::array();
         fmt::print("{:>6} {:>12} {:>14} {:>12} {:>14} {:>18}{}\n", "robots", "control", "steps/s", "x real time",
                    "ns/step", "ns/robot-step", a->product ? "  product: x real time  ns/robot-step" : "");
         double base20 = 0.0;
         double base1 = 0.0;
         for (std::size_t n : a->robots) {
           for (double period : {0.05, 0.001}) {
             const Sample s = measure(n, period, a->seconds, a->threads);
             const double per_robot = s.ns_per_step / static_cast<double>(n);
             std::optional<Sample> p;
             if (a->product && period == 0.05) {  // (lambda_2 at every 1 ms step: nobody runs that)
               p = measureProduct(n, period, a->seconds, a->threads);
             }
             fmt::print("{:>6} {:>12} {:>14.0f} {:>12.0f} {:>14.0f} {:>18.1f}{}\n", n,
                        period == 0.05 ? "20 Hz" : "every step", s.steps_per_s, s.rtf, s.ns_per_step, per_robot,
                        p ? fmt::format("  {:>20.1f} {:>14.1f}", p->rtf, p->ns_per_step / static_cast<double>(n)) : "");
             double& base = period == 0.05 ? base20 : base1;
             if (base == 0.0) {
               base = s.ns_per_step;
             }
             out.push_back({{"robots", n},
                            {"control_period_s", period},
                            {"steps_per_s", s.steps_per_s},
                            {"real_time_factor", s.rtf},
                            {"ns_per_step", s.ns_per_step},
                            {"ns_per_robot_step", per_robot},
                            {"cost_vs_smallest", s.ns_per_step / base}});
             if (p) {
               out.back()["product_ns_per_robot_step"] = p->ns_per_step / static_cast<double>(n);
               out.back()["product_real_time_factor"] = p->rtf;
             }
           }
         }
         if (!a->json.empty()) {
           log::writeFileAtomically(a->json, out.dump(2) + "\n");
         }
         return 0;
       }});
}

}  // namespace morepucks::cli
