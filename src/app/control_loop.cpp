// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/control_loop.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "morepucks/control/control_step.hpp"
#include "morepucks/control/graph.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/sim/group_diagnostics.hpp"

namespace morepucks::app {

const char* toString(GateReason reason) {
  switch (reason) {
    case GateReason::none: return "none";
    case GateReason::not_visible: return "not_visible";
    case GateReason::stale_pose: return "stale_pose";
    case GateReason::uncertain_pose: return "uncertain_pose";
    case GateReason::link_down: return "link_down";
    case GateReason::outside_arena: return "outside_arena";
    case GateReason::controller_error: return "controller_error";
    case GateReason::non_finite: return "non_finite_command";
    case GateReason::halted: return "halted";
  }
  return "?";
}

ControlLoop::ControlLoop(const Experiment& experiment)
    : experiment_(experiment),
      channel_(experiment.channel, experiment.simulation.seed * 7919ULL + 17),
      period_s_(1.0 / experiment.control_rate_hz) {
  for (const auto& r : experiment_.robots) {
    addRobot(r, Timestamp{0});
  }
  events_.clear();  // the initial robots are not "added while running"
}

void ControlLoop::build(Slot& slot) {
  slot.control = std::make_unique<control::RobotControl>(slot.setup.controller, slot.setup.params, slot.setup.model,
                                                         experiment_.safety_filter);
  slot.reset_done = false;
  slot.latched = GateReason::none;
}

void ControlLoop::addRobot(const ExperimentRobot& robot, Timestamp now) {
  if (slots_.count(robot.id) != 0) {
    throw InvalidArgument(fmt::format("robot {} is already part of the experiment", robot.id.value));
  }
  Slot slot;
  slot.setup = robot;
  build(slot);
  slots_.emplace(robot.id, std::move(slot));
  // Only the newcomer is reset (at its first step); the others keep their state and see the new
  // group in ControlInput::active.
  events_.push_back(
      {now, robot.id, EventKind::robot_added,
       fmt::format("robot {} ({}) added with controller {}", robot.id.value, robot.name, robot.controller)});
}

bool ControlLoop::removeRobot(RobotId id, Timestamp now) {
  if (slots_.erase(id) == 0) {
    return false;
  }
  channel_.remove(id);
  events_.push_back({now, id, EventKind::robot_removed, fmt::format("robot {} removed", id.value)});
  return true;
}

bool ControlLoop::setController(RobotId id, const std::string& name, const control::ParamSet& params, Timestamp now) {
  auto it = slots_.find(id);
  if (it == slots_.end()) {
    return false;
  }
  Slot& slot = it->second;
  slot.setup.controller = name;
  slot.setup.params = params;
  build(slot);
  events_.push_back({now, id, EventKind::controller_changed, fmt::format("robot {} now runs {}", id.value, name)});
  return true;
}

bool ControlLoop::setManual(RobotId id, std::optional<control::WheelSpeeds> wheels, Timestamp now) {
  auto it = slots_.find(id);
  if (it == slots_.end()) {
    return false;
  }
  it->second.manual = wheels;
  events_.push_back({now, id, wheels ? EventKind::manual : EventKind::automatic,
                     wheels ? fmt::format("robot {} driven by hand ({:.0f}, {:.0f}) steps/s", id.value,
                                          wheels->left_steps_s, wheels->right_steps_s)
                            : fmt::format("robot {} back to its controller", id.value)});
  return true;
}

std::vector<RobotId> ControlLoop::robots() const {
  std::vector<RobotId> out;
  for (const auto& [id, s] : slots_) {
    out.push_back(id);
  }
  return out;
}

std::vector<Event> ControlLoop::takeEvents() {
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

void ControlLoop::gateEvent(Slot& slot, GateReason reason, Timestamp stamp, const std::string& detail) {
  if (reason == slot.last_gate) {
    return;  // report transitions only
  }
  if (reason == GateReason::none && slot.last_gate == GateReason::halted) {
    events_.push_back({stamp, slot.setup.id, EventKind::resumed, fmt::format("robot {} resumes", slot.setup.id.value)});
  } else if (reason == GateReason::none) {
    events_.push_back({stamp, slot.setup.id, EventKind::safety_clear,
                       fmt::format("robot {} resumes ({} cleared)", slot.setup.id.value, toString(slot.last_gate))});
  } else if (reason == GateReason::halted) {
    events_.push_back({stamp, slot.setup.id, EventKind::halted,
                       fmt::format("robot {} held still (paused or stopping)", slot.setup.id.value)});
  } else {
    std::string cause = toString(reason);
    if (!detail.empty()) {
      cause += " (" + detail + ")";
    }
    events_.push_back({stamp, slot.setup.id, EventKind::safety_stop,
                       fmt::format("robot {} held at zero: {}", slot.setup.id.value, cause), cause});
  }
  slot.last_gate = reason;
}

GateReason ControlLoop::gateFor(Slot& slot, const RobotObservation* self, LinkHealth link, std::string& detail) {
  if (halted_) {
    return GateReason::halted;
  }
  if (slot.latched != GateReason::none) {
    return slot.latched;
  }
  if (self == nullptr || !self->hasPose()) {
    return GateReason::not_visible;
  }
  if (self->age_s > experiment_.safety.max_pose_age_s) {
    detail = self->source == PoseSource::predicted
                 ? fmt::format("unseen, no step counters for {:.0f} ms", self->age_s * 1000.0)
                 : fmt::format("pose {:.0f} ms old", self->age_s * 1000.0);
    return GateReason::stale_pose;
  }
  if (self->source != PoseSource::camera && self->pos_std_m > experiment_.safety.max_position_std_m) {
    detail = fmt::format("position std {:.1f} mm", self->pos_std_m * 1000.0);
    return GateReason::uncertain_pose;
  }
  if (link == LinkHealth::down || (link == LinkHealth::degraded && experiment_.safety.stop_on_degraded_link)) {
    return GateReason::link_down;
  }
  if (!experiment_.vision.arena.inside(self->pose.position(), experiment_.safety.arena_margin_m)) {
    detail = fmt::format("at ({:.3f}, {:.3f}) m", self->pose.x_m, self->pose.y_m);
    slot.latched = GateReason::outside_arena;
    return slot.latched;
  }
  return GateReason::none;
}

void ControlLoop::resetIfNeeded(Slot& slot, const RobotObservation& self, double t_s) {
  if (slot.reset_done) {
    return;
  }
  control::ResetContext ctx;
  ctx.self = slot.setup.id;
  for (const auto& [id, s] : slots_) {
    ctx.group.push_back(id);
  }
  ctx.initial_pose = self.pose;
  ctx.arena = &experiment_.vision.arena;
  ctx.seed = experiment_.simulation.seed * 1000003ULL + static_cast<std::uint64_t>(slot.setup.id.value);
  ctx.t_s = t_s;
  ctx.geometry = &experiment_.geometry;
  slot.reset_done = true;
  try {
    slot.control->reset(ctx);
  } catch (const std::exception& e) {
    slot.latched = GateReason::controller_error;
    events_.push_back(
        {fromSeconds(t_s), slot.setup.id, EventKind::controller_error,
         fmt::format("controller \"{}\" failed to reset: {}; robot stopped", slot.setup.controller, e.what())});
  }
}

RobotCommand ControlLoop::stepRobot(Slot& slot, const WorldSnapshot& snapshot, const RobotObservation* self,
                                    double dt_s, LinkHealth link, std::vector<control::OutgoingMessage>& outbox,
                                    const std::array<double, 8>* proximity) {
  RobotCommand out;
  out.id = slot.setup.id;
  const double t_s = toSeconds(snapshot.stamp);
  std::string detail;
  // 1. preconditions that make a command unsafe whatever the controller says
  GateReason gate = gateFor(slot, self, link, detail);
  // 2. the control function (run even while gated by transient reasons, so estimators keep up)
  const bool can_run = self != nullptr && self->hasPose() && slot.latched == GateReason::none;
  if (can_run) {
    resetIfNeeded(slot, *self, t_s);
  }
  if (can_run && slot.latched != GateReason::none) {
    gate = slot.latched;
  } else if (can_run) {
    control::ControlInput in = channel_.perceive(*self, t_s, slot.control->scope());
    in.step = control_step_;
    in.dt_s = dt_s;
    in.arena = &experiment_.vision.arena;
    in.group_size = slots_.size();
    in.active = active_;
    if (proximity != nullptr) {
      in.proximity = *proximity;
    }
    control::ControlResult res = slot.control->step(std::move(in));
    for (auto& line : res.step.dropped_messages) {
      events_.push_back({snapshot.stamp, slot.setup.id, EventKind::message_dropped, std::move(line)});
    }
    if (res.filter_infeasible_began) {
      events_.push_back({snapshot.stamp, slot.setup.id, EventKind::safety_filter_infeasible,
                         "safety filter: no command keeps every barrier; the least-violating one is sent"});
    }
    out.command = res.step.output.command;
    out.actuation = res.actuation;
    out.diagnostics = std::move(res.step.output.diagnostics);
    outbox = std::move(res.step.output.outbox);
    if (res.step.fault != control::StepFault::none) {
      slot.latched =
          res.step.fault == control::StepFault::threw || res.step.fault == control::StepFault::refused_command
              ? GateReason::controller_error
              : GateReason::non_finite;
      gate = slot.latched;
      detail = res.step.detail;
    }
  }
  // 3. what the wheels get: the adapter's wheel speeds, a manual drive, or a stop
  if (gate == GateReason::none && slot.manual) {
    out.command = control::Command::wheels(slot.manual->left_steps_s, slot.manual->right_steps_s);
    out.wheels = control::saturateWheels(*slot.manual, slot.setup.model.epuck.max_speed_steps_s);
    out.actuation.kind = control::Actuation::Kind::wheels;
    out.actuation.wheels = out.wheels;
    slot.control->stopped();  // an acceleration law restarts from rest when the hand lets go
  } else if (gate == GateReason::none) {
    out.wheels = out.actuation.kind == control::Actuation::Kind::wheels ? out.actuation.wheels : control::WheelSpeeds{};
  } else {
    out.wheels = {};
    out.actuation = control::Actuation::stop();
    slot.control->stopped();
  }
  out.forward_m_s = 0.5 * (out.wheels.left_steps_s + out.wheels.right_steps_s) * slot.setup.model.epuck.metresPerStep();
  out.gate = gate;
  gateEvent(slot, gate, snapshot.stamp, detail);
  return out;
}

std::optional<TickResult> ControlLoop::process(const WorldSnapshot& snapshot,
                                               const std::map<RobotId, LinkHealth>& links,
                                               const std::map<RobotId, std::array<double, 8>>& proximity) {
  const double t = toSeconds(snapshot.stamp);
  if (next_tick_s_ && t + 1e-9 < *next_tick_s_) {
    return std::nullopt;
  }
  const double dt = last_tick_stamp_ ? toSeconds(snapshot.stamp - *last_tick_stamp_) : period_s_;
  last_tick_s_ = t;
  last_tick_stamp_ = snapshot.stamp;
  next_tick_s_ = next_tick_s_ ? *next_tick_s_ + period_s_ : t + period_s_;
  if (*next_tick_s_ <= t) {
    next_tick_s_ = t + period_s_;  // fell behind: do not try to catch up with a burst
  }
  // What the camera measured, shared through the emulated channel.
  // The velocities are the control loop's own estimates (the same estimator as the simulator's).
  std::vector<RobotObservation> measured;
  active_.clear();
  for (const auto& obs : snapshot.robots) {
    auto slot = slots_.find(obs.id);
    if (slot == slots_.end()) {
      continue;
    }
    RobotObservation o = obs;
    if (o.hasPose()) {
      o.velocity = slot->second.control->observe(snapshot.stamp, o.pose);
    } else {
      slot->second.control->lostSight();
      o.velocity = {};
    }
    measured.push_back(o);
  }
  for (const auto& [id, slot] : slots_) {
    active_.push_back(id);  // every robot of the experiment is present, seen or not (a std::map: sorted)
  }
  channel_.publish(t, measured);
  TickResult result;
  result.stamp = snapshot.stamp;
  result.sequence = snapshot.sequence;
  result.control_step = control_step_;
  std::vector<std::pair<RobotId, std::vector<control::OutgoingMessage>>> outboxes;
  for (auto& [id, slot] : slots_) {
    const auto link_it = links.find(id);
    const LinkHealth link = link_it == links.end() ? LinkHealth::ready : link_it->second;
    std::vector<control::OutgoingMessage> outbox;
    const RobotId robot = id;  // a structured binding cannot be captured before C++20 (clang)
    const auto seen =
        std::find_if(measured.begin(), measured.end(), [&](const RobotObservation& o) { return o.id == robot; });
    const RobotObservation* self = seen == measured.end() ? nullptr : &*seen;
    const auto px = proximity.find(id);
    result.commands.push_back(
        stepRobot(slot, snapshot, self, dt, link, outbox, px == proximity.end() ? nullptr : &px->second));
    if (!outbox.empty()) {
      outboxes.emplace_back(id, std::move(outbox));
    }
  }
  for (const auto& [id, outbox] : outboxes) {
    channel_.send(id, t, outbox);
  }
  std::vector<Vec2> seen;
  for (const auto& obs : measured) {
    if (obs.hasPose()) {
      seen.push_back(obs.pose.position());
    }
  }
  const sim::GroupGraph group = sim::groupGraph(seen, experiment_.channel);
  result.lambda2_true = group.lambda2_true;
  result.components = group.components;
  result.obstacle_clearance_m = sim::obstacleClearance(
      experiment_.vision.arena, seen,
      experiment_.robots.empty() ? EpuckGeometry{}.body_radius_m : experiment_.robots[0].model.body_radius_m);
  result.dt_s = dt;
  ++control_step_;
  return result;
}

}  // namespace morepucks::app
