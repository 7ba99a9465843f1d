// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "morepucks/control/controller.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/sim/channel.hpp"
#include "morepucks/sim/robot_models.hpp"
#include "morepucks/sim/scenario.hpp"

namespace morepucks::sim {

/// A simulated robot with its control function.
struct SimRobot {
  RobotSpec spec;
  RobotBody body;
  std::unique_ptr<control::ControlFunction> controller;
  control::ViewScope scope = control::ViewScope::Neighbourhood;
  control::Command last_command;
  std::vector<control::Diagnostic> diagnostics;
  bool halted = false;  ///< stopped by the framework (controller threw or returned non-finite)
  std::string halt_reason;
};

/// Something the simulator reports (controller failures, robots halted).
struct SimEvent {
  double t_s = 0.0;
  RobotId robot;
  std::string kind;  ///< "controller_error", "non_finite_command"
  std::string message;
};

/// Fixed-step simulation of a scenario. Deterministic: the same scenario and seed give the same
/// trajectory bit for bit. Not thread-safe.
class Simulator {
 public:
  /// @throws Error when a controller cannot be built.
  explicit Simulator(const Scenario& scenario);

  /// One physics step of dt_s; controllers run first when a control tick is due.
  void step();
  /// Runs whole steps until time t_s (or the end).
  void runUntil(double t_s);
  /// True once duration_s is reached or the stop condition holds.
  bool finished() const;

  double time_s() const { return static_cast<double>(steps_) * scenario_.dt_s; }
  std::uint64_t steps() const { return steps_; }
  std::uint64_t controlSteps() const { return control_steps_; }
  /// True if the next step() starts with a control tick.
  bool controlTickDue() const { return steps_ % steps_per_control_ == 0; }
  /// Time between two control ticks: control_period_s rounded to whole physics steps.
  double controlPeriod_s() const { return static_cast<double>(steps_per_control_) * scenario_.dt_s; }
  const Scenario& scenario() const { return scenario_; }
  const std::vector<SimRobot>& robots() const { return robots_; }
  /// Ground truth as a snapshot (every robot visible, age 0).
  WorldSnapshot truth() const;
  /// Events since the last call.
  std::vector<SimEvent> takeEvents();
  const Channel& channel() const { return channel_; }
  /// Largest distance of a robot to the group's centroid, now.
  double spread() const;
  /// Smallest distance between two robots, now.
  double minimumDistance() const;

 private:
  void controlTick();
  void resolveCollisions();
  Pose2D measure(const Pose2D& truth);

  Scenario scenario_;
  std::vector<SimRobot> robots_;
  Channel channel_;
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uint64_t steps_ = 0;
  std::uint64_t control_steps_ = 0;
  std::uint64_t steps_per_control_ = 1;
  std::vector<SimEvent> events_;
  std::vector<std::size_t> sweep_order_;  // robots sorted by x, for collision checks
  bool stop_condition_met_ = false;
};

}  // namespace morepucks::sim
