// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "morepucks/control/controller.hpp"
#include "morepucks/control/robot_control.hpp"
#include "morepucks/model/event.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/sim/channel.hpp"
#include "morepucks/sim/robot_models.hpp"
#include "morepucks/sim/scenario.hpp"
#include "morepucks/sim/spatial_grid.hpp"
#include "morepucks/sim/worker_pool.hpp"

namespace morepucks::sim {

/// A simulated robot with its control (function, velocity estimator, command adapter).
struct SimRobot {
  /// @throws Error when the controller cannot be built.
  SimRobot(const RobotSpec& s, const control::SafetyFilterConfig& filter)
      : spec(s),
        body(s.model, s.initial_pose),
        control(std::make_unique<control::RobotControl>(s.controller, s.params, s.model, filter)) {}

  RobotSpec spec;
  RobotBody body;  ///< meaningful while active
  std::unique_ptr<control::RobotControl> control;
  control::Command last_command;
  control::Actuation last_actuation;
  std::vector<control::Diagnostic> diagnostics;
  bool halted = false;  ///< stopped by the framework (controller threw, returned non-finite, refused kind)
  std::string halt_reason;
  /// Present in the world: joined (active_from_s reached and its start spot free) and not yet left.
  /// An inactive robot has no body in the world, is not perceived, gets no messages and no rows.
  bool active = false;
  bool left = false;
  bool waiting_for_spot = false;  ///< active_from_s reached, start spot occupied
  std::optional<double> joined_at_s;
  std::optional<double> left_at_s;
};

/// Fixed-step simulation of a scenario. Deterministic: the same scenario and seed give the same
/// trajectory bit for bit, whatever the number of threads. Not thread-safe (its own helper threads
/// aside).
///
/// With several threads the robots' motion, their emulated proximity sensors, their views of the
/// channel and their controllers' steps run in slices of the robot list on a WorkerPool; everything
/// that draws random numbers, and everything a robot's step hands back (events, commands,
/// messages), is taken in robot order on the calling thread afterwards. Controllers are stepped
/// concurrently (one object per robot; they must not share mutable state).
class Simulator {
 public:
  /// `threads`: how many cores to use (1: the caller's only; 0: all). @throws Error when a
  /// controller cannot be built.
  explicit Simulator(const Scenario& scenario, std::size_t threads = 1);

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
  /// What the sensors measured at the last control tick (active robots, by id, with the velocity
  /// estimates), and its stamp: the poses the controllers acted on.
  const std::vector<RobotObservation>& lastMeasured() const { return last_measured_; }
  std::optional<Timestamp> lastTickStamp() const { return last_tick_; }
  /// Time between two control ticks: control_period_s rounded to whole physics steps.
  double controlPeriod_s() const { return static_cast<double>(steps_per_control_) * scenario_.dt_s; }
  const Scenario& scenario() const { return scenario_; }
  /// Every declared robot, by id; check `active` before reading its body.
  const std::vector<SimRobot>& robots() const { return robots_; }
  /// The ids of the robots active now, sorted.
  std::vector<RobotId> activeIds() const;
  /// Ground truth of the active robots as a snapshot (every robot visible, age 0).
  WorldSnapshot truth() const;
  /// Events since the last call: controller faults (controller_error, non_finite_command,
  /// non_finite_message, refused_command), message_dropped and the group changes (robot_joined,
  /// join_delayed, robot_left), stamped with the simulated time.
  std::vector<Event> takeEvents();
  const Channel& channel() const { return channel_; }
  /// Largest distance of an active robot to the active group's centroid, now.
  double spread() const;
  /// Smallest distance between two active robots, now.
  double minimumDistance() const;
  /// Positions of the active robots, by id.
  std::vector<Vec2> activePositions() const;
  /// The simulator's threads, for the runner's own per-robot work (log rows) between steps.
  WorkerPool& pool() { return *pool_; }

 private:
  void controlTick();
  /// Activates the robots whose time came (start spot free) and removes those whose time is over.
  void updateGroup();
  void activate(SimRobot& r, double t_s);
  bool spotFree(const SimRobot& r) const;
  /// The emulated IR readings of every active e-puck (by robot index), from the true poses.
  std::vector<std::optional<ProximityReadings>> emulateProximity();
  void resolveCollisions();
  Pose2D measure(const Pose2D& truth);
  /// Step 2 of a control tick: every controller steps on what it perceives; what they hand back is
  /// applied in robot order.
  void stepControllers(const std::vector<SimRobot*>& present, const std::vector<RobotObservation>& measured,
                       const std::vector<std::optional<ProximityReadings>>& proximity, double t, double dt);

  Scenario scenario_;
  std::vector<SimRobot> robots_;
  Channel channel_;
  std::mt19937_64 noise_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uint64_t steps_ = 0;
  std::uint64_t control_steps_ = 0;
  std::uint64_t steps_per_control_ = 1;
  std::vector<Event> events_;
  std::vector<RobotId> group_;          // every declared robot, sorted
  std::optional<Timestamp> last_tick_;  // stamp of the previous control tick
  std::vector<RobotObservation> last_measured_;
  std::mt19937_64 proximity_rng_;
  std::vector<std::size_t> proximity_order_;  // active e-pucks sorted by x, for the neighbour sweep
  std::vector<std::size_t> sweep_order_;      // robots sorted by x, for collision checks
  struct SweepBody {
    Vec2 p;  // position, pushed in place while the pairs are resolved
    double radius_m;
    bool moved;
  };
  std::vector<SweepBody> sweep_;       // the bodies of sweep_order_, in its order (one contiguous pass)
  std::vector<std::size_t> strips_;    // where the collision sweep's strips begin (and n at the end)
  mutable SpatialGrid distance_grid_;  // scratch of the minimum distances
  bool stop_condition_met_ = false;
  std::vector<RobotId> active_ids_;  // the tick's active robots, sorted (ControlInput::active views it)
  std::unique_ptr<WorkerPool> pool_;
};

}  // namespace morepucks::sim
