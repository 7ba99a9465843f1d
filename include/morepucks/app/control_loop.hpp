// SPDX-License-Identifier: GPL-3.0-or-later
// The deterministic heart of an experiment: given a snapshot of tracked poses (and the state of
// each robot's link), it decides which control step is due, builds each robot's decentralised view
// through the emulated channel, runs its control function, converts the command into wheel speeds
// and passes it through the safety gate. No threads, clocks or I/O: the runtime calls it live and
// `replay` calls it on logged poses, with identical results.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "morepucks/app/experiment.hpp"
#include "morepucks/control/controller.hpp"
#include "morepucks/control/feedback_linearization.hpp"
#include "morepucks/control/robot_control.hpp"
#include "morepucks/model/event.hpp"
#include "morepucks/model/snapshot.hpp"
#include "morepucks/sim/channel.hpp"

namespace morepucks::app {

/// Why the gate stopped a robot (None: the command passed).
enum class GateReason {
  none,
  not_visible,     ///< no pose: the camera does not see the robot and nothing predicts it
  stale_pose,      ///< the pose (a prediction: its counters) is older than safety.max_pose_age_s
  uncertain_pose,  ///< the estimated position's standard deviation passed safety.max_position_std_m
  link_down,
  outside_arena,
  controller_error,
  non_finite,
  halted
};
const char* toString(GateReason reason);

enum class LinkHealth { ready, degraded, down };

struct RobotCommand {
  RobotId id;
  control::Command command;      ///< what the control function returned (zero when it did not run)
  control::Actuation actuation;  ///< what the model's command adapter made of it (stop when gated)
  control::WheelSpeeds wheels;   ///< what is sent: zero when gated
  double forward_m_s = 0.0;      ///< the wheels' mean speed in m/s (the robot's own wheel geometry)
  GateReason gate = GateReason::none;
  std::vector<control::Diagnostic> diagnostics;
};

struct TickResult {
  Timestamp stamp{0};          ///< the snapshot's stamp
  std::uint64_t sequence = 0;  ///< the snapshot's sequence number
  std::uint64_t control_step = 0;
  std::vector<RobotCommand> commands;  ///< one per robot, by id
  double dt_s = 0.0;                   ///< time since the previous control step (the nominal period at the first)
  /// The group diagnostic lambda2_true: algebraic connectivity of chapter 4's weighted sensing graph
  /// (channel.sensing_range_m, channel.weight_threshold) of the robots seen in this snapshot. Unset
  /// with fewer than two robots seen or an unlimited sensing range.
  std::optional<double> lambda2_true;
  int components = 1;  ///< of the disk graph of the robots seen, within the sensing range
  /// Smallest clearance between a seen robot's body and an obstacle (unset without obstacles).
  std::optional<double> obstacle_clearance_m;
};

class ControlLoop {
 public:
  ControlLoop(const Experiment& experiment);

  /// @throws Error when the controller cannot be built.
  void addRobot(const ExperimentRobot& robot, Timestamp now);
  /// false when the robot is unknown.
  bool removeRobot(RobotId id, Timestamp now);
  /// Replaces a robot's control function (clears latched stops). false when unknown. @throws Error
  bool setController(RobotId id, const std::string& name, const control::ParamSet& params, Timestamp now);
  /// Manual drive: the robot gets these wheel speeds instead of its controller's (still through the
  /// safety gate); nullopt returns it to its controller. false when unknown.
  bool setManual(RobotId id, std::optional<control::WheelSpeeds> wheels, Timestamp now);
  /// Stops every robot until haltAll(false).
  void haltAll(bool halted) { halted_ = halted; }
  bool halted() const { return halted_; }

  /// Runs a control step if one is due at the snapshot's stamp (the first snapshot at or after each
  /// multiple of the control period), else returns nothing. `links` gives each robot's link health
  /// (missing = ready).
  /// `proximity` gives the e-pucks' latest IR readings (missing: none known), passed to the controllers.
  std::optional<TickResult> process(const WorldSnapshot& snapshot, const std::map<RobotId, LinkHealth>& links,
                                    const std::map<RobotId, std::array<double, 8>>& proximity = {});
  /// Events since the last call (safety_stop, safety_clear, halted, resumed, robot_added,
  /// robot_removed, controller_changed, manual, automatic, message_dropped).
  std::vector<Event> takeEvents();
  std::vector<RobotId> robots() const;
  const Experiment& experiment() const { return experiment_; }

 private:
  struct Slot {
    ExperimentRobot setup;
    std::unique_ptr<control::RobotControl> control;
    GateReason last_gate = GateReason::none;
    GateReason latched = GateReason::none;  ///< stays until the controller is replaced
    bool reset_done = false;
    std::optional<control::WheelSpeeds> manual;
  };
  void build(Slot& slot);
  RobotCommand stepRobot(Slot& slot, const WorldSnapshot& snapshot, const RobotObservation* self, double dt_s,
                         LinkHealth link, std::vector<control::OutgoingMessage>& outbox,
                         const std::array<double, 8>* proximity);
  GateReason gateFor(Slot& slot, const RobotObservation* self, LinkHealth link, std::string& detail);
  void resetIfNeeded(Slot& slot, const RobotObservation& self, double t_s);
  void gateEvent(Slot& slot, GateReason reason, Timestamp stamp, const std::string& detail);

  Experiment experiment_;
  sim::Channel channel_;
  std::map<RobotId, Slot> slots_;
  double period_s_;
  std::optional<double> next_tick_s_;
  std::optional<double> last_tick_s_;
  std::optional<Timestamp> last_tick_stamp_;
  std::uint64_t control_step_ = 0;
  bool halted_ = false;
  std::vector<Event> events_;
  std::vector<RobotId> active_;  // the robots of the experiment at this tick, sorted
};

}  // namespace morepucks::app
