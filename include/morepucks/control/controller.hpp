// SPDX-License-Identifier: GPL-3.0-or-later
// The control-function interface. A control function is a deterministic object, one per robot:
// the framework builds what its robot may see (neighbours in sensing range, delayed and lossy, and
// the messages neighbours sent through the emulated channel) and calls step() at the control rate.
// No clocks, sleeps, I/O or Qt inside: the same object runs in the simulator, in replays and on
// hardware.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "morepucks/control/parameters.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks {
class GeometrySet;
}

namespace morepucks::control {

struct ModelConfig;

/// What a command means; the dynamics adapter of the robot model turns it into actuation.
enum class CommandKind {
  velocity,      ///< planar velocity of the controlled point, m/s (single integrator laws)
  acceleration,  ///< planar acceleration of the controlled point, m/s² (double integrator laws)
  unicycle,      ///< forward speed (m/s) and turn rate (rad/s)
  wheel_speeds,  ///< e-puck wheel speeds, steps/s
  force,         ///< planar force on the body, N (Lagrangian and double-integrator laws)
};

const char* toString(CommandKind kind);

struct Command {
  CommandKind kind = CommandKind::velocity;
  Vec2 planar;                 ///< Velocity: m/s; Acceleration: m/s²; Force: N
  double v_m_s = 0.0;          ///< Unicycle
  double omega_rad_s = 0.0;    ///< Unicycle
  double left_steps_s = 0.0;   ///< WheelSpeeds
  double right_steps_s = 0.0;  ///< WheelSpeeds

  static Command velocity(Vec2 v_m_s) {
    Command c;
    c.kind = CommandKind::velocity;
    c.planar = v_m_s;
    return c;
  }
  static Command acceleration(Vec2 a_m_s2) {
    Command c;
    c.kind = CommandKind::acceleration;
    c.planar = a_m_s2;
    return c;
  }
  static Command force(Vec2 f_n) {
    Command c;
    c.kind = CommandKind::force;
    c.planar = f_n;
    return c;
  }
  static Command unicycle(double v, double omega) {
    Command c;
    c.kind = CommandKind::unicycle;
    c.v_m_s = v;
    c.omega_rad_s = omega;
    return c;
  }
  static Command wheels(double left, double right) {
    Command c;
    c.kind = CommandKind::wheel_speeds;
    c.left_steps_s = left;
    c.right_steps_s = right;
    return c;
  }
  static Command stop() { return wheels(0.0, 0.0); }

  bool isFinite() const {
    return morepucks::isFinite(planar) && std::isfinite(v_m_s) && std::isfinite(omega_rad_s) &&
           std::isfinite(left_steps_s) && std::isfinite(right_steps_s);
  }
};

/// Upper bounds of the emulated radio: what one robot may send per step.
inline constexpr std::size_t kMaxMessagesPerStep = 8;
inline constexpr std::size_t kMaxMessageValues = 64;

/// A message received from a neighbour through the emulated channel.
struct Message {
  RobotId sender;
  std::optional<RobotId> recipient;  ///< empty: broadcast
  std::uint32_t topic = 0;           ///< free for the controller family (e.g. message type)
  std::vector<double> data;          ///< at most kMaxMessageValues numbers
  double sent_t_s = 0.0;             ///< sender's time stamp
};

/// A message to send this step: broadcast to every neighbour in communication range, or to one.
struct OutgoingMessage {
  std::optional<RobotId> recipient;
  std::uint32_t topic = 0;
  std::vector<double> data;
};

/// What a robot perceives of one neighbour.
struct Neighbour {
  RobotId id;
  Pose2D pose;         ///< as measured (possibly delayed)
  Twist2D velocity;    ///< estimate
  double age_s = 0.0;  ///< how old the measurement is
  double distance_m = 0.0;
};

/// A read-only view of a sorted list of robot ids that the framework owns: valid during the step()
/// it was given to (copy the ids to keep them). One list serves every robot of a step, so a step
/// costs nothing per robot for it, even in a group of 10 000.
class RobotIdList {
 public:
  RobotIdList() = default;
  RobotIdList(const std::vector<RobotId>& ids)  // NOLINT(google-explicit-constructor): a view of it
      : data_(ids.data()), size_(ids.size()) {}
  const RobotId* begin() const { return data_; }
  const RobotId* end() const { return data_ + size_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  RobotId operator[](std::size_t i) const { return data_[i]; }
  bool contains(RobotId id) const { return std::binary_search(begin(), end(), id); }
  std::vector<RobotId> toVector() const { return {begin(), end()}; }

 private:
  const RobotId* data_ = nullptr;
  std::size_t size_ = 0;
};

/// Everything a control function may look at for one step.
struct ControlInput {
  RobotId self;
  std::uint64_t step = 0;             ///< control step index since reset
  double t_s = 0.0;                   ///< time since the start of the run
  double dt_s = 0.0;                  ///< control period
  Pose2D pose;                        ///< own measured pose
  Twist2D velocity;                   ///< own velocity estimate
  std::vector<Neighbour> neighbours;  ///< sorted by id; the whole group for ViewScope::whole_group
  std::vector<Message> inbox;         ///< messages delivered this step, in arrival order
  const Arena* arena = nullptr;
  std::size_t group_size = 0;  ///< number of robots in the experiment (known a priori)
  /// Distance of the feedback-linearised point ahead of the axle (0 for point robots). A planar
  /// velocity command moves that point, so position laws should be written on controlledPoint().
  double lookahead_m = 0.0;
  /// Velocity estimate of the controlled point (the point a planar command moves), m/s.
  Vec2 point_velocity;
  /// The robot model this function drives: its kind, limits and parameters (never null when the
  /// framework calls step(); include morepucks/control/robot_model.hpp to read it).
  const ModelConfig* model = nullptr;
  /// The ranges of the emulated channel (infinity: unlimited).
  double sensing_range_m = std::numeric_limits<double>::infinity();
  double communication_range_m = std::numeric_limits<double>::infinity();
  /// Delta of chapter 4's weighted sensing graph (the channel's weight_threshold): the weight
  /// exp(-d^2 / 2 sigma^2) has fallen to it at sensing_range_m (control::weightSigma).
  double weight_threshold = 0.1;
  /// The robots active now (joined and not yet left), self included, sorted.
  RobotIdList active;
  /// E-pucks: the eight IR proximity readings (firmware units, offset-calibrated; larger is closer),
  /// sensors 0..7 clockwise from the front right. Empty when the robot has none or none is known yet.
  std::optional<std::array<double, 8>> proximity;

  /// The point a Velocity/Acceleration command moves, for any pose (own or a neighbour's).
  Vec2 controlledPoint(const Pose2D& p) const {
    return {p.x_m + lookahead_m * std::cos(p.theta_rad), p.y_m + lookahead_m * std::sin(p.theta_rad)};
  }
  /// This robot's controlled point.
  Vec2 controlledPoint() const { return controlledPoint(pose); }
};

/// A named scalar a control function exposes for plots and logs (e.g. an estimate of lambda_2).
struct Diagnostic {
  std::string name;
  double value = 0.0;
};

struct ControlOutput {
  Command command;
  std::vector<OutgoingMessage> outbox;  ///< at most kMaxMessagesPerStep
  std::vector<Diagnostic> diagnostics;
};

/// Context given to reset(): who the function controls and the group it belongs to.
struct ResetContext {
  RobotId self;
  std::vector<RobotId> group;  ///< every robot declared in the experiment (active or not), sorted
  Pose2D initial_pose;
  const Arena* arena = nullptr;
  std::uint64_t seed = 0;  ///< for controllers that need randomness: seed a local generator
  /// The named curves, polygons and point sets the scenario or experiment declares (never null when
  /// the framework calls reset(); empty when none is declared). Parameters refer to them by name.
  const GeometrySet* geometry = nullptr;
  double t_s = 0.0;  ///< when the robot joins (0 for robots active from the start)
};

/// Base class of every control function. One instance controls one robot.
class ControlFunction {
 public:
  virtual ~ControlFunction() = default;
  ControlFunction() = default;
  ControlFunction(const ControlFunction&) = delete;
  ControlFunction& operator=(const ControlFunction&) = delete;

  /// Clears per-robot state; called before the first step and whenever the run restarts.
  virtual void reset(const ResetContext& context) { (void)context; }
  /// Computes this step's command. May throw; the framework then stops the robot.
  virtual ControlOutput step(const ControlInput& input) = 0;
};

/// Which part of the world the framework shows a control function.
enum class ViewScope {
  neighbourhood,  ///< only neighbours within the sensing range (the decentralised default)
  whole_group,    ///< every robot, whatever the range (MORE-pucks allowed it)
};

}  // namespace morepucks::control
