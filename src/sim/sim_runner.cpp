// SPDX-License-Identifier: GPL-3.0-or-later
// Runs a scenario headless and writes its output folder (see sim_runner.hpp).
#include "morepucks/sim/sim_runner.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iterator>
#include <limits>
#include <map>
#include <optional>

#include <fmt/compile.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/event_log.hpp"
#include "morepucks/log/log_format.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/log/progress.hpp"
#include "morepucks/log/row_slices.hpp"
#include "morepucks/log/trajectory_plot.hpp"
#include "morepucks/sim/closest_approach.hpp"
#include "morepucks/sim/group_diagnostics.hpp"
#include "morepucks/sim/simulator.hpp"

namespace morepucks::sim {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTrajectoryHeader =
    "t,robot,x_m,y_m,theta_rad,vx_m_s,vy_m_s,omega_rad_s,left_cmd_steps_s,right_cmd_steps_s,halted";

/// How often the plot takes a pose: at most ~2000 per robot and ~2 million in all (a 10 000-robot
/// run's plot then holds 200 per robot, 48 MB, and draws in about a second).
double plotPeriod(const Scenario& s) {
  const double robots = static_cast<double>(std::max<std::size_t>(1, s.robots.size()));
  const double points_per_robot = std::clamp(2.0e6 / robots, 50.0, 2000.0);
  return std::max(s.log_period_s, s.duration_s / points_per_robot);
}

/// One simulation with its output files: the rows, events and aggregates as the run goes.
class SimulationRun {
 public:
  SimulationRun(const Scenario& scenario, const SimulationOptions& options)
      : scenario_(scenario),
        options_(options),
        running_(options.out_dir),
        logger_(log::runLogger(path("log.txt"), options.console_log)),
        sim_(scenario, options.threads),
        traj_(logPath("trajectory.csv"), kTrajectoryHeader, options.overwrite),
        events_(logPath("events.csv"), options.overwrite),
        diagnostics_(logPath("diagnostics.csv"), options.overwrite),
        log_every_(std::max<std::uint64_t>(
            1, static_cast<std::uint64_t>(std::llround(scenario.log_period_s / scenario.dt_s)))),
        plot_period_s_(plotPeriod(scenario)),
        bar_(fmt::format("simulate {}", scenario.name)) {
    log::writeFileAtomically(path("scenario.json"), scenario.document.dump(2) + "\n");
    for (const auto& r : sim_.robots()) {
      series_[r.spec.id.value] = {r.spec.id, r.spec.name, {}};
    }
    m_.name = scenario.name;
    m_.source = scenario.source;
    s_.seed = scenario.seed;
    s_.requested_duration_s = scenario.duration_s;
    s_.dt_s = scenario.dt_s;
    s_.robots = sim_.robots().size();
    s_.initial_spread_m = sim_.spread();
    s_.min_inter_robot_distance_m = std::numeric_limits<double>::infinity();
    s_.min_controlled_point_distance_m = std::numeric_limits<double>::infinity();
    trackMinimumDistances();
  }

  std::string path(const char* name) const { return (fs::path(options_.out_dir) / name).string(); }
  /// A log's path in the scenario's log format.
  std::string logPath(const char* csv_name) const {
    return (fs::path(options_.out_dir) / log::logFileName(csv_name, scenario_.log_format)).string();
  }

  log::RunMetrics run() {
    logger_->info("scenario \"{}\" from {}: {} robots, {:.1f} s, dt {} s, control every {} s, seed {}", scenario_.name,
                  scenario_.source, scenario_.robots.size(), scenario_.duration_s, scenario_.dt_s,
                  scenario_.control_period_s, scenario_.seed);
    const auto wall_start = std::chrono::steady_clock::now();
    record();
    while (!sim_.finished()) {
      if (options_.interrupt != nullptr && options_.interrupt->load()) {
        s_.interrupted = true;
        logger_->warn("interrupted at t={:.3f} s; writing what was simulated", sim_.time_s());
        break;
      }
      step();
    }
    if (sim_.steps() % log_every_ != 0 && !s_.interrupted) {
      record();
    }
    traj_.flush();
    events_.flush();
    diagnostics_.flush();
    s_.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    finishMetrics();
    writeOutputs();
    return m_;
  }

 private:
  /// One physics step, with the diagnostics of a control tick, the events and the rows it brings.
  void step() {
    const bool tick = sim_.controlTickDue();
    const double tick_t = sim_.time_s();
    std::vector<Vec2> positions;  // the active group at the tick, before the step moves it
    std::optional<double> clearance;
    if (tick) {
      positions = sim_.activePositions();
      clearance = obstacleClearance();
    }
    sim_.step();
    trackMinimumDistances();
    if (tick) {
      recordTick(tick_t, positions, clearance);
    }
    drainEvents();
    if (sim_.steps() % log_every_ == 0 || sim_.finished()) {
      record();
    }
    if (options_.progress && (sim_.steps() & 1023U) == 0) {
      bar_.update(sim_.time_s() / scenario_.duration_s,
                  fmt::format("t={:.1f}s spread={:.3f}m", sim_.time_s(), sim_.spread()));
    }
  }

  std::optional<double> obstacleClearance() const {
    std::optional<double> clearance;
    for (const auto& r : sim_.robots()) {
      if (r.active && !scenario_.arena.obstacles.empty()) {
        const double c = scenario_.arena.distanceToObstacles(r.body.pose().position()) - r.body.config().body_radius_m;
        clearance = clearance ? std::min(*clearance, c) : c;
      }
    }
    return clearance;
  }

  void recordTick(double tick_t, const std::vector<Vec2>& positions, std::optional<double> clearance) {
    std::vector<DiagnosticsRecorder::RobotDiagnostics> reported;
    for (const auto& r : sim_.robots()) {
      if (r.active && !r.halted) {
        reported.emplace_back(r.spec.id, &r.diagnostics);
        diagnostics_.effort(r.last_command, sim_.controlPeriod_s());
      }
    }
    diagnostics_.tick(tick_t, sim_.controlPeriod_s(), reported,
                      graph_.update(positions, scenario_.channel, &sim_.pool()), &sim_.pool());
    if (clearance) {
      diagnostics_.clearance(*clearance);
    }
  }

  void record() {
    const double t = sim_.time_s();
    // The rows formatted (and for a compressed log compressed) in slices on the simulator's
    // threads, written in robot order.
    const auto& robots = sim_.robots();
    rows_.reset(sim_.pool().threads(), traj_.compressed());
    sim_.pool().forEachSlice(
        robots.size(),
        [&](std::size_t k, std::size_t begin, std::size_t end) {
          auto out = fmt::appender(rows_.text(k));
          for (std::size_t i = begin; i < end; ++i) {
            const SimRobot& r = robots[i];
            if (!r.active) {
              continue;  // absent robots have no rows
            }
            const Pose2D& p = r.body.pose();
            const Twist2D v = r.body.twist();
            const auto w = r.body.wheelCommands();
            // (compiled: the format is not parsed again for each of a large swarm's rows)
            fmt::format_to(out, FMT_COMPILE("{:.4f},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.0f},{:.0f},{}\n"),
                           t, r.spec.id.value, p.x_m, p.y_m, p.theta_rad, v.vx_m_s, v.vy_m_s, v.omega_rad_s,
                           w.left_steps_s, w.right_steps_s, r.halted ? 1 : 0);
            rows_.counted(k);
          }
          rows_.close(k);
        },
        256);
    rows_.writeTo(traj_);
    if (t + 1e-9 >= next_plot_t_) {
      for (const auto& r : sim_.robots()) {
        if (r.active) {
          series_[r.spec.id.value].poses.push_back(r.body.pose());
        }
      }
      next_plot_t_ += plot_period_s_;
    }
  }

  /// The closest approach of bodies and of controlled points, after every physics step.
  void trackMinimumDistances() {
    closest_.update(sim_.robots(), sim_.time_s(), sim_.pool());
    s_.min_inter_robot_distance_m = closest_.bodies_m();
    s_.min_inter_robot_distance_t_s = closest_.bodiesAt_s();
    s_.min_controlled_point_distance_m = closest_.points_m();
  }

  void drainEvents() {
    for (const auto& e : sim_.takeEvents()) {
      ++m_.events;
      logger_->warn("t={:.3f} s robot {}: {}", toSeconds(e.stamp), e.robot.value, e.message);
      events_.write(e);
    }
  }

  void finishMetrics() {
    m_.duration_s = sim_.time_s();
    s_.steps = sim_.steps();
    m_.control_steps = sim_.controlSteps();
    s_.real_time_factor = s_.wall_time_s > 0.0 ? m_.duration_s / s_.wall_time_s : 0.0;
    s_.final_spread_m = sim_.spread();
    s_.stop_condition_met = sim_.finished() && m_.duration_s + 0.5 * scenario_.dt_s < scenario_.duration_s;
    for (const auto& r : sim_.robots()) {
      s_.halted_robots += r.halted ? 1 : 0;
      m_.robot_times[r.spec.id] = {r.joined_at_s, r.left_at_s};
    }
    s_.messages_sent = sim_.channel().messagesSent();
    s_.messages_delivered = sim_.channel().messagesDelivered();
    s_.messages_lost = sim_.channel().messagesLost();
    diagnostics_.addToMetrics(m_.group);
    m_.simulator = s_;
    if (scenario_.success) {
      m_.success = scenario_.success->met(toJson(m_));  // it may judge any other metric
    }
  }

  void writeOutputs() {
    if (options_.progress) {
      bar_.finish(fmt::format("t={:.1f}s spread={:.3f}m", m_.duration_s, s_.final_spread_m));
    }
    log::writeFileAtomically(path("metrics.json"), toJson(m_).dump(2) + "\n");
    if (options_.plot) {
      std::vector<log::TrajectorySeries> list;
      for (auto& [id, s] : series_) {
        list.push_back(std::move(s));
      }
      log::writeTrajectoryPlot(
          path("trajectory.png"), scenario_.arena, scenario_.geometry, list,
          fmt::format("{}: {} robots, {:.1f} s, seed {}", scenario_.name, s_.robots, m_.duration_s, scenario_.seed));
    }
    logger_->info("done: {:.1f} s simulated in {:.2f} s wall ({:.{}f}x real time), final spread {:.3f} m",
                  m_.duration_s, s_.wall_time_s, s_.real_time_factor, s_.real_time_factor < 10.0 ? 2 : 0,
                  s_.final_spread_m);
    logger_->flush();
    running_.finish();
  }

  const Scenario& scenario_;
  const SimulationOptions& options_;
  log::RunningMarker running_;              ///< until metrics.json and the plot are written (first: before any log)
  std::shared_ptr<spdlog::logger> logger_;  // this run's own logger: studies run simulations in parallel
  Simulator sim_;
  log::CsvWriter traj_;
  log::RowSlices rows_;  ///< record()'s, kept: their compressors are reused
  log::EventLog events_;
  DiagnosticsRecorder diagnostics_;
  GroupGraphSolver graph_;  ///< lambda_2 tick after tick, warm-started
  ClosestApproach closest_;
  std::map<int, log::TrajectorySeries> series_;
  std::uint64_t log_every_;
  double plot_period_s_;
  double next_plot_t_ = 0.0;
  log::ProgressBar bar_;
  log::RunMetrics m_;
  log::SimulatorMetrics s_;  // m_.simulator once the run is done
};

}  // namespace

log::RunMetrics runSimulation(const Scenario& scenario, const SimulationOptions& options) {
  for (const log::LogFormat f : {log::LogFormat::csv, log::LogFormat::csv_gz}) {
    log::prepareOutputDir(options.out_dir, log::logFileName("trajectory.csv", f), options.overwrite);
  }
  // An earlier run's logs in the other format would be found before this run's: they go.
  const log::LogFormat other =
      scenario.log_format == log::LogFormat::csv ? log::LogFormat::csv_gz : log::LogFormat::csv;
  for (const char* name : {"trajectory.csv", "diagnostics.csv", "events.csv"}) {
    std::error_code ec;
    fs::remove(fs::path(options.out_dir) / log::logFileName(name, other), ec);
  }
  SimulationRun run(scenario, options);
  return run.run();
}

}  // namespace morepucks::sim
