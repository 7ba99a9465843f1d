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

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/event_log.hpp"
#include "morepucks/log/log_format.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/log/progress.hpp"
#include "morepucks/log/trajectory_plot.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/sim/group_diagnostics.hpp"
#include "morepucks/sim/simulator.hpp"
#include "morepucks/sim/spatial_grid.hpp"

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
    diagnostics_.tick(tick_t, sim_.controlPeriod_s(), reported, graph_.update(positions, scenario_.channel));
    if (clearance) {
      diagnostics_.clearance(*clearance);
    }
  }

  void record() {
    const double t = sim_.time_s();
    // The rows formatted in slices on the simulator's threads, written in robot order.
    const auto& robots = sim_.robots();
    std::vector<fmt::memory_buffer> slices(sim_.pool().threads());
    std::vector<std::size_t> counts(slices.size(), 0);
    sim_.pool().forEach(
        robots.size(),
        [&](std::size_t begin, std::size_t end) {
          const std::size_t k = begin * slices.size() / robots.size();  // (slices are contiguous and ordered)
          auto out = fmt::appender(slices[k]);
          for (std::size_t i = begin; i < end; ++i) {
            const SimRobot& r = robots[i];
            if (!r.active) {
              continue;  // absent robots have no rows
            }
            const Pose2D& p = r.body.pose();
            const Twist2D v = r.body.twist();
            const auto w = r.body.wheelCommands();
            fmt::format_to(out, "{:.4f},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.0f},{:.0f},{}\n", t,
                           r.spec.id.value, p.x_m, p.y_m, p.theta_rad, v.vx_m_s, v.vy_m_s, v.omega_rad_s,
                           w.left_steps_s, w.right_steps_s, r.halted ? 1 : 0);
            ++counts[k];
          }
        },
        256);
    for (std::size_t k = 0; k < slices.size(); ++k) {
      traj_.writeRows(std::string_view(slices[k].data(), slices[k].size()), counts[k]);
    }
    if (t + 1e-9 >= next_plot_t_) {
      for (const auto& r : sim_.robots()) {
        if (r.active) {
          series_[r.spec.id.value].poses.push_back(r.body.pose());
        }
      }
      next_plot_t_ += plot_period_s_;
    }
  }

  /// The closest approach of bodies and of controlled points, checked at every physics step. No
  /// pair gets closer than its distance at the last exact check less twice the largest move of a
  /// robot since (a controlled point's: plus its lookahead times the turn), so steps where that
  /// bound keeps every pair above the minima so far skip the check. The check itself looks only for
  /// pairs within kSkipMargin of the minima, in one grid of the centres for both (two controlled
  /// points are at least their centres' distance less both lookaheads apart), its rows in slices on
  /// the simulator's threads: the values of a full closest-pair search at every step.
  void trackMinimumDistances() {
    if (!minimumsCouldBeNew()) {
      return;
    }
    bodies_.clear();
    points_.clear();
    double lookahead = 0.0;
    for (const auto& r : sim_.robots()) {
      if (r.active) {
        const Pose2D& p = r.body.pose();
        const double l = r.body.config().controlledPointOffset_m();
        lookahead = std::max(lookahead, l);
        bodies_.push_back(p.position());
        points_.push_back({p.x_m + l * std::cos(p.theta_rad), p.y_m + l * std::sin(p.theta_rad)});
      }
    }
    if (!std::isfinite(s_.min_inter_robot_distance_m) || !std::isfinite(s_.min_controlled_point_distance_m)) {
      checked_body_m_ = minimumPairDistance(bodies_, grid_);  // the first check: a full search
      checked_point_m_ = minimumPairDistance(points_, grid_);
    } else {
      nearPairs(s_.min_inter_robot_distance_m + kSkipMargin_m, s_.min_controlled_point_distance_m + kSkipMargin_m,
                lookahead);
    }
    if (checked_body_m_ < s_.min_inter_robot_distance_m) {
      s_.min_inter_robot_distance_m = checked_body_m_;
      s_.min_inter_robot_distance_t_s = sim_.time_s();
    }
    s_.min_controlled_point_distance_m = std::min(s_.min_controlled_point_distance_m, checked_point_m_);
    checked_at_.clear();
    for (const auto& r : sim_.robots()) {
      checked_at_.push_back(r.active ? std::optional<Pose2D>(r.body.pose()) : std::nullopt);
    }
  }

  /// The closest pair of bodies within `body_range` and of controlled points within `point_range`
  /// (checked_*_m_: its distance, else the range, a lower bound).
  void nearPairs(double body_range, double point_range, double lookahead) {
    struct Closest {
      double d2 = std::numeric_limits<double>::infinity();
      std::size_t i = 0;
      std::size_t j = 0;
      void offer(double e2, std::size_t a, std::size_t b) {
        if (e2 < d2 || (e2 == d2 && std::make_pair(a, b) < std::make_pair(i, j))) {
          d2 = e2;
          i = a;
          j = b;
        }
      }
    };
    // (cells of the range even where that is far below the robots' spacing, so that a cluster in
    // contact does not share a few coarse cells)
    grid_.assign(bodies_, std::max(body_range, point_range + 2.0 * lookahead), 128.0);
    std::vector<std::pair<Closest, Closest>> slices(sim_.pool().threads());
    const std::size_t rows = grid_.columns() == 0 ? 1 : grid_.rows();
    sim_.pool().forEach(
        rows,
        [&](std::size_t begin, std::size_t end) {
          auto& [body, point] = slices[begin * slices.size() / rows];
          grid_.forEachCandidatePair(
              [&](std::size_t a, std::size_t b) {
                body.offer(squaredNorm(bodies_[b] - bodies_[a]), a, b);
                point.offer(squaredNorm(points_[b] - points_[a]), a, b);
              },
              begin, end);
        },
        256);  // (rows: a few hundred microseconds of work before a helper is worth waking)
    Closest body;
    Closest point;
    for (const auto& [b, p] : slices) {
      body.offer(b.d2, b.i, b.j);
      point.offer(p.d2, p.i, p.j);
    }
    const auto distanceOf = [](const Closest& c, const std::vector<Vec2>& pts, double range) {
      if (std::isfinite(c.d2) && WithinRange(range)(pts[c.i], pts[c.j])) {
        return distance(pts[c.i], pts[c.j]);
      }
      return range;  // no pair within the range
    };
    checked_body_m_ = distanceOf(body, bodies_, body_range);
    checked_point_m_ = distanceOf(point, points_, point_range);
  }

  /// False when the bound above proves that neither minimum can have fallen below the run's so far.
  bool minimumsCouldBeNew() const {
    const auto& robots = sim_.robots();
    if (checked_at_.size() != robots.size()) {
      return true;
    }
    double moved = 0.0;   // the largest move of a body since the check
    double turned = 0.0;  // ... of a controlled point
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const SimRobot& r = robots[i];
      if (r.active != checked_at_[i].has_value()) {
        return true;  // the group changed
      }
      if (!r.active) {
        continue;
      }
      const Pose2D& p = r.body.pose();
      const Pose2D& q = *checked_at_[i];
      const double d = std::sqrt(squaredNorm(p.position() - q.position()));
      moved = std::max(moved, d);
      turned = std::max(turned,
                        d + r.body.config().controlledPointOffset_m() * std::abs(wrapToPi(p.theta_rad - q.theta_rad)));
    }
    const double margin = 1e-12;  // far above the rounding of the sums
    return !(checked_body_m_ - 2.0 * moved - margin > s_.min_inter_robot_distance_m &&
             checked_point_m_ - 2.0 * turned - margin > s_.min_controlled_point_distance_m);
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
  }

  const Scenario& scenario_;
  const SimulationOptions& options_;
  std::shared_ptr<spdlog::logger> logger_;  // this run's own logger: studies run simulations in parallel
  Simulator sim_;
  log::CsvWriter traj_;
  log::EventLog events_;
  DiagnosticsRecorder diagnostics_;
  GroupGraphSolver graph_;                         ///< lambda_2 tick after tick, warm-started
  static constexpr double kSkipMargin_m = 0.005;   ///< how far above the minima a check looks
  std::vector<std::optional<Pose2D>> checked_at_;  ///< every robot's pose at the last exact minimum check
  double checked_body_m_ = 0.0;                    ///< the minima then (or lower bounds of them)
  double checked_point_m_ = 0.0;
  std::vector<Vec2> bodies_;  ///< scratch of the check: the active robots' centres
  std::vector<Vec2> points_;  ///< ... and controlled points
  SpatialGrid grid_;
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
