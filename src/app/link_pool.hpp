// SPDX-License-Identifier: GPL-3.0-or-later
// The robot links of a run: one I/O thread and a link per robot (on its serial port, or on an
// emulated e-puck of the simulated arena), what each was opened with, their health and fresh IR
// readings for the control step, the wheel commands, the stops each robot confirmed, battery
// polling and the link metrics. Thread-safe.
#pragma once

#include <array>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "morepucks/app/control_loop.hpp"
#include "morepucks/app/experiment.hpp"
#include "morepucks/app/pose_fusion.hpp"
#include "morepucks/app/simulated_world.hpp"
#include "morepucks/comm/link.hpp"
#include "morepucks/comm/port.hpp"
#include "morepucks/log/run_metrics.hpp"

namespace morepucks::app {

class LinkPool {
 public:
  /// Runs on the io thread at every state change of a robot's link.
  using StateHandler = std::function<void(RobotId, comm::LinkState)>;
  /// Runs on the io thread with every stop's outcome (comm::Link::onStop).
  using StopHandler = std::function<void(RobotId, const comm::StopReport&)>;
  LinkPool(StateHandler on_state, StopHandler on_stop) : on_state_(std::move(on_state)), on_stop_(std::move(on_stop)) {}
  LinkPool(const LinkPool&) = delete;
  LinkPool& operator=(const LinkPool&) = delete;

  /// Starts the io thread; `world` (may be null) gives "emulated" robots their device.
  void start(SimulatedWorld* world);
  bool started() const { return io_ != nullptr; }
  /// Opens (or reopens) the link of `r`; nothing for port "none" (dry run). Needs start(). Robots
  /// on the same Bluetooth adapter connect one at a time: a link starts once the one before it on
  /// its adapter is ready or has failed.
  void open(const ExperimentRobot& r);
  /// Waits for every link to be ready, at most `timeout_s` in all; `late` hears of each that is not.
  void waitReady(double timeout_s, const std::function<void(RobotId, const comm::Link&)>& late) const;
  /// What robot `id`'s link was last opened with.
  std::optional<ExperimentRobot> setup(RobotId id) const;
  /// Stops the wheels of robot `id` and closes its link (it stays known). false when unknown.
  bool close(RobotId id);
  /// Closes the link of robot `id` and forgets it.
  void remove(RobotId id);
  /// Every robot's wheels to 0 (the links stay open).
  void stopAllWheels() const;
  /// Waits until every link has handed its last speed command to the port (or is not ready), at
  /// most until `deadline`.
  void waitWheelCommandsSent(std::chrono::steady_clock::time_point deadline) const;
  /// Stops every robot and closes its link, all at once: each link repeats its stop until the
  /// robot confirms it or `budget_ms` passes; then silences their state changes. Returns each
  /// robot's outcome.
  std::map<RobotId, comm::StopReport> closeAll(int budget_ms = 2000);
  /// Sends every command of the tick to its robot's link.
  void send(const TickResult& tick) const;
  std::map<RobotId, LinkHealth> health() const;
  /// The step counters every link received since the last call, in arrival order, each stamped
  /// with when the robot read them (comm::SensorSnapshot::steps_sampled: steadyNow() time). At most
  /// kMaxOdometryQueued wait; older ones are dropped (odometryDropped()).
  std::vector<OdometrySample> takeOdometry();
  std::uint64_t odometryDropped() const;
  static constexpr std::size_t kMaxOdometryQueued = 100000;
  /// The IR readings the links polled, when under half a second old.
  std::map<RobotId, std::array<double, 8>> freshProximity() const;
  /// Asks every ready link for its battery state; the replies come on the io thread.
  void pollBatteries();
  std::map<RobotId, log::LinkMetrics> metrics() const;

 private:
  using Links = std::map<RobotId, std::shared_ptr<comm::Link>>;
  Links links() const;

  StateHandler on_state_;
  StopHandler on_stop_;
  SimulatedWorld* world_ = nullptr;
  std::unique_ptr<comm::IoThread> io_;  // declared before the links: it outlives them
  mutable std::mutex mutex_;
  Links links_;
  std::map<RobotId, ExperimentRobot> setups_;
  std::map<RobotId, std::string> battery_;    // the last battery reply of each robot ("3650 (87%)")
  std::map<RobotId, bool> stop_unconfirmed_;  // the last stop report of each robot was unconfirmed
  /// Per adapter: the robot whose first connection is under way, and those waiting for it.
  struct AdapterQueue {
    std::optional<RobotId> connecting;
    std::deque<RobotId> waiting;
  };
  std::map<std::string, AdapterQueue> adapters_;
  bool closing_ = false;               // closeAll() began: no queued link starts any more
  mutable std::mutex odometry_mutex_;  // the io thread's counters, waiting for the processing thread
  std::deque<OdometrySample> odometry_;
  std::map<RobotId, Timestamp> last_steps_;  // the steps_time of each robot's latest counters taken
  std::uint64_t odometry_dropped_ = 0;
  void counters(RobotId id, const comm::SensorSnapshot& s);
  /// A robot's first connection ended (ready or failed): the next on its adapter starts.
  void connectionSettled(RobotId id);
};

}  // namespace morepucks::app
