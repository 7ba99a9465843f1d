// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/sim_runner.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/log/atomic_file.hpp"
#include "morepucks/log/csv_writer.hpp"
#include "morepucks/log/logging.hpp"
#include "morepucks/log/output_dir.hpp"
#include "morepucks/log/progress.hpp"
#include "morepucks/log/trajectory_plot.hpp"
#include "morepucks/sim/group_diagnostics.hpp"
#include "morepucks/sim/simulator.hpp"

namespace morepucks::sim {

namespace fs = std::filesystem;

SimulationMetrics runSimulation(const Scenario& scenario, const SimulationOptions& options) {
  log::prepareOutputDir(options.out_dir, "trajectory.csv", options.overwrite);
  const auto path = [&](const char* name) { return (fs::path(options.out_dir) / name).string(); };
  // This run's own logger: studies run simulations on parallel threads.
  auto logger = log::runLogger(path("log.txt"), options.console_log);
  logger->info("scenario \"{}\" from {}: {} robots, {:.1f} s, dt {} s, control every {} s, seed {}", scenario.name,
               scenario.source, scenario.robots.size(), scenario.duration_s, scenario.dt_s, scenario.control_period_s,
               scenario.seed);

  Simulator sim(scenario);
  log::writeFileAtomically(path("scenario.json"), scenario.document.dump(2) + "\n");
  log::CsvWriter traj(path("trajectory.csv"),
                      "t,robot,x_m,y_m,theta_rad,vx_m_s,vy_m_s,omega_rad_s,left_cmd_steps_s,right_cmd_steps_s,halted",
                      options.overwrite);
  log::CsvWriter events(path("events.csv"), "t,robot,kind,message", options.overwrite);
  DiagnosticsRecorder diagnostics(path("diagnostics.csv"), options.overwrite);

  std::map<int, log::TrajectorySeries> series;
  for (const auto& r : sim.robots()) {
    series[r.spec.id.value] = {r.spec.id, r.spec.name, {}};
  }
  SimulationMetrics m;
  m.robots = sim.robots().size();
  m.initial_spread_m = sim.spread();
  m.min_inter_robot_distance_m = std::numeric_limits<double>::infinity();
  m.min_controlled_point_distance_m = sim.minimumControlledPointDistance();

  const auto log_every =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(scenario.log_period_s / scenario.dt_s)));
  // Plot at most ~2000 points per robot.
  const double plot_period_s = std::max(scenario.log_period_s, scenario.duration_s / 2000.0);
  double next_plot_t = 0.0;
  log::ProgressBar bar(fmt::format("simulate {}", scenario.name));
  const auto wall_start = std::chrono::steady_clock::now();

  auto record = [&]() {
    const double t = sim.time_s();
    for (const auto& r : sim.robots()) {
      if (!r.active) {
        continue;  // absent robots have no rows
      }
      const Pose2D& p = r.body.pose();
      const Twist2D v = r.body.twist();
      const auto w = r.body.wheelCommands();
      traj.writeRow(fmt::format("{:.4f},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.0f},{:.0f},{}", t,
                                r.spec.id.value, p.x_m, p.y_m, p.theta_rad, v.vx_m_s, v.vy_m_s, v.omega_rad_s,
                                w.left_steps_s, w.right_steps_s, r.halted ? 1 : 0));
    }
    if (t + 1e-9 >= next_plot_t) {
      for (const auto& r : sim.robots()) {
        if (r.active) {
          series[r.spec.id.value].poses.push_back(r.body.pose());
        }
      }
      next_plot_t += plot_period_s;
    }
    const double dmin = sim.minimumDistance();
    if (dmin < m.min_inter_robot_distance_m) {
      m.min_inter_robot_distance_m = dmin;
      m.min_inter_robot_distance_t_s = t;
    }
  };
  auto drainEvents = [&]() {
    for (const auto& e : sim.takeEvents()) {
      ++m.events;
      logger->warn("t={:.3f} s robot {}: {}", e.t_s, e.robot.value, e.message);
      events.writeRow(fmt::format("{:.4f},{},{},{}", e.t_s, e.robot.value, e.kind, log::csvField(e.message)));
      events.flush();
    }
  };

  record();
  while (!sim.finished()) {
    if (options.interrupt != nullptr && options.interrupt->load()) {
      m.interrupted = true;
      logger->warn("interrupted at t={:.3f} s; writing what was simulated", sim.time_s());
      break;
    }
    const bool tick = sim.controlTickDue();
    const double tick_t = sim.time_s();
    std::vector<Vec2> positions;  // the active group at the tick, before the step moves it
    std::optional<double> clearance;
    if (tick) {
      positions = sim.activePositions();
      for (const auto& r : sim.robots()) {
        if (r.active && !scenario.arena.obstacles.empty()) {
          const double c = scenario.arena.distanceToObstacles(r.body.pose().position()) - r.body.config().body_radius_m;
          clearance = clearance ? std::min(*clearance, c) : c;
        }
      }
    }
    sim.step();
    m.min_controlled_point_distance_m =
        std::min(m.min_controlled_point_distance_m, sim.minimumControlledPointDistance());
    if (tick) {
      std::vector<DiagnosticsRecorder::RobotDiagnostics> reported;
      for (const auto& r : sim.robots()) {
        if (r.active && !r.halted) {
          reported.emplace_back(r.spec.id, &r.diagnostics);
          diagnostics.effort(r.last_command, sim.controlPeriod_s());
        }
      }
      diagnostics.tick(tick_t, sim.controlPeriod_s(), reported, groupGraph(positions, scenario.channel));
      if (clearance) {
        diagnostics.clearance(*clearance);
      }
    }
    drainEvents();
    if (sim.steps() % log_every == 0 || sim.finished()) {
      record();
    }
    if (options.progress && (sim.steps() & 1023U) == 0) {
      bar.update(sim.time_s() / scenario.duration_s,
                 fmt::format("t={:.1f}s spread={:.3f}m", sim.time_s(), sim.spread()));
    }
  }
  if (sim.steps() % log_every != 0 && !m.interrupted) {
    record();
  }
  traj.flush();
  events.flush();
  diagnostics.flush();
  m.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  m.duration_s = sim.time_s();
  m.steps = sim.steps();
  m.control_steps = sim.controlSteps();
  m.real_time_factor = m.wall_time_s > 0.0 ? m.duration_s / m.wall_time_s : 0.0;
  m.final_spread_m = sim.spread();
  m.stop_condition_met = sim.finished() && m.duration_s + 0.5 * scenario.dt_s < scenario.duration_s;
  for (const auto& r : sim.robots()) {
    m.halted_robots += r.halted ? 1 : 0;
  }
  if (options.progress) {
    bar.finish(fmt::format("t={:.1f}s spread={:.3f}m", m.duration_s, m.final_spread_m));
  }

  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["source"] = scenario.source;
  j["seed"] = scenario.seed;
  j["robots"] = m.robots;
  j["duration_s"] = m.duration_s;
  j["requested_duration_s"] = scenario.duration_s;
  j["dt_s"] = scenario.dt_s;
  j["steps"] = m.steps;
  j["control_steps"] = m.control_steps;
  j["wall_time_s"] = m.wall_time_s;
  j["real_time_factor"] = m.real_time_factor;
  j["min_inter_robot_distance_m"] = std::isfinite(m.min_inter_robot_distance_m)
                                        ? nlohmann::json(m.min_inter_robot_distance_m)
                                        : nlohmann::json(nullptr);
  j["min_inter_robot_distance_t_s"] = m.min_inter_robot_distance_t_s;
  j["min_controlled_point_distance_m"] = std::isfinite(m.min_controlled_point_distance_m)
                                             ? nlohmann::json(m.min_controlled_point_distance_m)
                                             : nlohmann::json(nullptr);
  j["initial_spread_m"] = m.initial_spread_m;
  j["final_spread_m"] = m.final_spread_m;
  j["halted_robots"] = m.halted_robots;
  j["events"] = m.events;
  j["messages"] = {{"sent", sim.channel().messagesSent()},
                   {"delivered", sim.channel().messagesDelivered()},
                   {"lost", sim.channel().messagesLost()}};
  diagnostics.addToMetrics(j);
  nlohmann::json times = nlohmann::json::object();
  for (const auto& r : sim.robots()) {
    times[std::to_string(r.spec.id.value)] = {
        {"joined_s", r.joined_at_s ? nlohmann::json(*r.joined_at_s) : nlohmann::json(nullptr)},
        {"left_s", r.left_at_s ? nlohmann::json(*r.left_at_s) : nlohmann::json(nullptr)}};
  }
  j["robot_times"] = std::move(times);
  j["interrupted"] = m.interrupted;
  j["stop_condition_met"] = m.stop_condition_met;
  if (scenario.success) {
    j["success"] = scenario.success->met(j);  // last: it may judge any metric above
  }
  log::writeFileAtomically(path("metrics.json"), j.dump(2) + "\n");

  if (options.plot) {
    std::vector<log::TrajectorySeries> list;
    for (auto& [id, s] : series) {
      list.push_back(std::move(s));
    }
    log::writeTrajectoryPlot(
        path("trajectory.png"), scenario.arena, scenario.geometry, list,
        fmt::format("{}: {} robots, {:.1f} s, seed {}", scenario.name, m.robots, m.duration_s, scenario.seed));
  }
  logger->info("done: {:.1f} s simulated in {:.2f} s wall ({:.0f}x real time), final spread {:.3f} m", m.duration_s,
               m.wall_time_s, m.real_time_factor, m.final_spread_m);
  logger->flush();
  return m;
}

}  // namespace morepucks::sim
