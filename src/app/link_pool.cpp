// SPDX-License-Identifier: GPL-3.0-or-later
// The robot links of a run (see link_pool.hpp).
#include "link_pool.hpp"

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "morepucks/comm/codec.hpp"

namespace morepucks::app {

namespace {

LinkHealth healthOf(comm::LinkState s) {
  switch (s) {
    case comm::LinkState::ready: return LinkHealth::ready;
    case comm::LinkState::connecting:
    case comm::LinkState::degraded: return LinkHealth::degraded;
    case comm::LinkState::disconnected:
    case comm::LinkState::stopped: return LinkHealth::down;
  }
  return LinkHealth::down;
}

/// A battery reply as the metrics show it: "b,3650 (87%)" -> "3650 (87%)".
std::string batteryText(std::string reply) {
  if (reply.rfind("b,", 0) == 0) {
    return reply.substr(2);
  }
  if (reply.rfind("z,", 0) == 0) {
    return "not reported by this firmware";
  }
  return reply;
}

/// What is left until `deadline`, in whole milliseconds, never negative.
int millisecondsUntil(std::chrono::steady_clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return static_cast<int>(std::max<std::int64_t>(0, left.count()));
}

}  // namespace

void LinkPool::start(SimulatedWorld* world) {
  world_ = world;
  io_ = std::make_unique<comm::IoThread>();
}

void LinkPool::open(const ExperimentRobot& r) {
  if (r.port == "none") {
    return;  // dry run: commands are computed and logged, never sent
  }
  std::string port = r.port;
  if (port == "emulated" && world_ != nullptr) {
    port = world_->devicePath(r.id);
    if (port.empty()) {
      port = world_->addRobot(r);
    }
  }
  comm::LinkConfig cfg;
  cfg.name = r.name;
  cfg.poll_period_ms = 100;
  auto link = comm::openLink(*io_, port, cfg);  // a serial device, or tcp://HOST[:PORT] for Wi-Fi
  const RobotId id = r.id;
  link->onStateChange([this, id](comm::LinkState s) {
    if (s != comm::LinkState::connecting) connectionSettled(id);
    on_state_(id, s);
  });
  link->onSensors([this, id](const comm::SensorSnapshot& s) { counters(id, s); });
  link->onStop([this, id](const comm::StopReport& report) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_unconfirmed_[id] = !report.confirmed;
    }
    if (on_stop_) on_stop_(id, report);
  });
  bool wait = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    links_[r.id] = link;
    setups_[r.id] = r;
    if (!r.adapter.empty()) {
      AdapterQueue& q = adapters_[r.adapter];
      wait = q.connecting.has_value() && *q.connecting != r.id;
      if (wait) {
        q.waiting.push_back(r.id);
      } else {
        q.connecting = r.id;
      }
    }
  }
  if (!wait) {
    link->start();
  }
}

void LinkPool::connectionSettled(RobotId id) {
  std::shared_ptr<comm::Link> next;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto setup = setups_.find(id);
    if (closing_ || setup == setups_.end() || setup->second.adapter.empty()) {
      return;
    }
    AdapterQueue& q = adapters_[setup->second.adapter];
    if (q.connecting != id) {
      return;
    }
    q.connecting.reset();
    while (!q.waiting.empty() && !next) {
      const RobotId n = q.waiting.front();
      q.waiting.pop_front();
      if (auto l = links_.find(n); l != links_.end()) {
        q.connecting = n;
        next = l->second;
      }
    }
  }
  if (next) {
    next->start();  // BlueZ opens one connection at a time per adapter
  }
}

void LinkPool::waitReady(double timeout_s, const std::function<void(RobotId, const comm::Link&)>& late) const {
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(timeout_s));
  for (const auto& [id, link] : links()) {
    if (!link->waitFor(comm::LinkState::ready, millisecondsUntil(deadline))) {
      late(id, *link);
    }
  }
}

std::optional<ExperimentRobot> LinkPool::setup(RobotId id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = setups_.find(id);
  return it == setups_.end() ? std::nullopt : std::optional<ExperimentRobot>(it->second);
}

bool LinkPool::close(RobotId id) {
  std::shared_ptr<comm::Link> link;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = links_.find(id);
    if (it == links_.end()) {
      return false;
    }
    link = it->second;
  }
  link->setSpeed(0, 0);
  link->stop(300);
  return true;
}

void LinkPool::remove(RobotId id) {
  std::shared_ptr<comm::Link> link;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = links_.find(id);
    if (it != links_.end()) {
      link = it->second;
      links_.erase(it);
    }
  }
  if (link) {
    link->setSpeed(0, 0);
    link->stop(300);
  }
}

void LinkPool::stopAllWheels() const {
  for (const auto& [id, l] : links()) {
    l->setSpeed(0, 0);
  }
}

void LinkPool::waitWheelCommandsSent(std::chrono::steady_clock::time_point deadline) const {
  for (const auto& [id, l] : links()) {
    l->waitMotorCommandSent(millisecondsUntil(deadline));
  }
}

std::map<RobotId, comm::StopReport> LinkPool::closeAll(int budget_ms) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  const Links all = links();
  std::map<RobotId, comm::StopReport> out;
  std::mutex m;
  std::vector<std::thread> stopping;  // every robot's stop at once, not one budget after another
  stopping.reserve(all.size());
  for (const auto& [id, l] : all) {
    stopping.emplace_back([&, id = id, l = l] {
      const comm::StopReport r = l->stop(budget_ms);
      std::lock_guard<std::mutex> lock(m);
      out[id] = r;
    });
  }
  for (auto& t : stopping) {
    t.join();
  }
  for (const auto& [id, l] : all) {
    l->onStateChange({});  // a link too wedged to report in time must not log after "stopped"
    l->onStop({});
    l->onSensors({});
  }
  return out;
}

void LinkPool::send(const TickResult& tick) const {
  const Links copy = links();
  for (const auto& c : tick.commands) {
    auto it = copy.find(c.id);
    if (it != copy.end()) {
      it->second->setSpeed(c.wheels.left_steps_s, c.wheels.right_steps_s);
    }
  }
}

std::map<RobotId, LinkHealth> LinkPool::health() const {
  std::map<RobotId, LinkHealth> out;
  for (const auto& [id, l] : links()) {
    out[id] = healthOf(l->state());
  }
  return out;
}

std::map<RobotId, std::array<double, 8>> LinkPool::freshProximity() const {
  std::map<RobotId, std::array<double, 8>> out;
  for (const auto& [id, l] : links()) {
    const comm::SensorSnapshot sensors = l->sensors();
    if (sensors.values.proximity && comm::steadyNow() - sensors.proximity_time < std::chrono::milliseconds(500)) {
      std::array<double, 8> p{};
      for (std::size_t k = 0; k < 8; ++k) {
        p[k] = (*sensors.values.proximity)[k];
      }
      out[id] = p;
    }
  }
  return out;
}

void LinkPool::counters(RobotId id, const comm::SensorSnapshot& s) {
  if (!s.values.steps) {
    return;
  }
  std::lock_guard<std::mutex> lock(odometry_mutex_);
  Timestamp& last = last_steps_[id];
  if (s.steps_time == last) {
    return;  // another sensor's update: these counters were taken already
  }
  last = s.steps_time;
  odometry_.push_back({id, s.steps_sampled, s.left_steps_total, s.right_steps_total});
  if (odometry_.size() > kMaxOdometryQueued) {
    odometry_.pop_front();
    ++odometry_dropped_;
  }
}

std::vector<OdometrySample> LinkPool::takeOdometry() {
  std::lock_guard<std::mutex> lock(odometry_mutex_);
  std::vector<OdometrySample> out(odometry_.begin(), odometry_.end());
  odometry_.clear();
  return out;
}

std::uint64_t LinkPool::odometryDropped() const {
  std::lock_guard<std::mutex> lock(odometry_mutex_);
  return odometry_dropped_;
}

void LinkPool::pollBatteries() {
  for (const auto& [id, l] : links()) {
    if (l->state() != comm::LinkState::ready) {
      continue;
    }
    const RobotId robot = id;
    l->queryAscii(comm::ascii::battery(), 'b', [this, robot](std::optional<std::string> reply) {
      if (reply) {
        std::lock_guard<std::mutex> lock(mutex_);
        battery_[robot] = batteryText(*reply);
      }
    });
  }
}

std::map<RobotId, log::LinkMetrics> LinkPool::metrics() const {
  std::map<RobotId, log::LinkMetrics> out;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [id, l] : links_) {
    const auto st = l->stats();
    log::LinkMetrics& m = out[id];
    m.state = comm::toString(l->state());
    m.firmware = l->version();
    m.requests = st.requests;
    m.replies = st.replies;
    m.timeouts = st.timeouts;
    m.motor_writes = st.motor_writes;
    m.rtt_mean_ms = st.rtt_mean_ms;
    m.rtt_p99_ms = st.rttPercentile(99);
    m.motor_watchdog_ms = l->motorWatchdogMs();
    m.speed_resends = st.speed_resends;
    m.unconfirmed_s = st.unconfirmed_s;
    const comm::WheelState w = l->wheels();
    if (!w.confirmed) {
      m.wheels = "unknown";
    } else if (w.current) {
      m.wheels = fmt::format("{} {}", w.confirmed->first, w.confirmed->second);
    } else {
      m.wheels = fmt::format("unconfirmed (last {} {})", w.confirmed->first, w.confirmed->second);
    }
    const auto u = stop_unconfirmed_.find(id);
    m.stop_unconfirmed = u != stop_unconfirmed_.end() && u->second && w.commanded == comm::WheelPair{0, 0};
    m.last_error = l->lastError();
    if (auto b = battery_.find(id); b != battery_.end()) {
      m.battery = b->second;
    }
  }
  return out;
}

LinkPool::Links LinkPool::links() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return links_;
}

}  // namespace morepucks::app
