// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/app/control_loop.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "morepucks/control/control_step.hpp"
#include "morepucks/control/graph.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::app {

const char* toString(GateReason reason) {
  switch (reason) {
    case GateReason::None: return "none";
    case GateReason::NotVisible: return "not_visible";
    case GateReason::StalePose: return "stale_pose";
    case GateReason::LinkDown: return "link_down";
    case GateReason::OutsideArena: return "outside_arena";
    case GateReason::ControllerError: return "controller_error";
    case GateReason::NonFinite: return "non_finite_command";
    case GateReason::Halted: return "halted";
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
  const auto& registry = control::ControllerRegistry::instance();
  slot.function = registry.create(slot.setup.controller, slot.setup.params);
  slot.scope = registry.find(slot.setup.controller)->scope;
  slot.reset_done = false;
  slot.latched = GateReason::None;
}

void ControlLoop::addRobot(const ExperimentRobot& robot, Timestamp now) {
  if (slots_.count(robot.id) != 0) {
    throw InvalidArgument(fmt::format("robot {} is already part of the experiment", robot.id.value));
  }
  Slot slot;
  slot.setup = robot;
  build(slot);
  slots_.emplace(robot.id, std::move(slot));
  // Everyone's group changed: formation ranks etc. are recomputed at the next step.
  for (auto& [id, s] : slots_) {
    s.reset_done = false;
  }
  events_.push_back(
      {now, robot.id, "robot_added",
       fmt::format("robot {} ({}) added with controller {}", robot.id.value, robot.name, robot.controller)});
}

bool ControlLoop::removeRobot(RobotId id, Timestamp now) {
  if (slots_.erase(id) == 0) {
    return false;
  }
  channel_.remove(id);
  for (auto& [rid, s] : slots_) {
    s.reset_done = false;
  }
  events_.push_back({now, id, "robot_removed", fmt::format("robot {} removed", id.value)});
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
  events_.push_back({now, id, "controller_changed", fmt::format("robot {} now runs {}", id.value, name)});
  return true;
}

bool ControlLoop::setManual(RobotId id, std::optional<control::WheelSpeeds> wheels, Timestamp now) {
  auto it = slots_.find(id);
  if (it == slots_.end()) {
    return false;
  }
  it->second.manual = wheels;
  events_.push_back({now, id, wheels ? "manual" : "automatic",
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

std::vector<ControlEvent> ControlLoop::takeEvents() {
  std::vector<ControlEvent> out;
  out.swap(events_);
  return out;
}

void ControlLoop::gateEvent(Slot& slot, GateReason reason, Timestamp stamp, const std::string& detail) {
  if (reason == slot.last_gate) {
    return;  // report transitions only
  }
  if (reason == GateReason::None && slot.last_gate == GateReason::Halted) {
    events_.push_back({stamp, slot.setup.id, "resumed", fmt::format("robot {} resumes", slot.setup.id.value)});
  } else if (reason == GateReason::None) {
    events_.push_back({stamp, slot.setup.id, "safety_clear",
                       fmt::format("robot {} resumes ({} cleared)", slot.setup.id.value, toString(slot.last_gate))});
  } else if (reason == GateReason::Halted) {
    events_.push_back(
        {stamp, slot.setup.id, "halted", fmt::format("robot {} held still (paused or stopping)", slot.setup.id.value)});
  } else {
    events_.push_back({stamp, slot.setup.id, "safety_stop",
                       fmt::format("robot {} stopped: {}{}", slot.setup.id.value, toString(reason),
                                   detail.empty() ? "" : " (" + detail + ")")});
  }
  slot.last_gate = reason;
}

RobotCommand ControlLoop::stepRobot(Slot& slot, const WorldSnapshot& snapshot, const RobotObservation* self,
                                    double dt_s, LinkHealth link, std::vector<control::OutgoingMessage>& outbox) {
  RobotCommand out;
  out.id = slot.setup.id;
  const double t_s = toSeconds(snapshot.stamp);
  GateReason gate = GateReason::None;
  std::string detail;
  // 1. preconditions that make a command unsafe whatever the controller says
  if (halted_) {
    gate = GateReason::Halted;
  } else if (slot.latched != GateReason::None) {
    gate = slot.latched;
  } else if (self == nullptr || !self->visible) {
    gate = GateReason::NotVisible;
  } else if (self->age_s > experiment_.safety.max_pose_age_s) {
    gate = GateReason::StalePose;
    detail = fmt::format("pose {:.0f} ms old", self->age_s * 1000.0);
  } else if (link == LinkHealth::Down || (link == LinkHealth::Degraded && experiment_.safety.stop_on_degraded_link)) {
    gate = GateReason::LinkDown;
  } else if (!experiment_.vision.arena.inside(self->pose.position(), experiment_.safety.arena_margin_m)) {
    gate = GateReason::OutsideArena;
    detail = fmt::format("at ({:.3f}, {:.3f}) m", self->pose.x_m, self->pose.y_m);
    slot.latched = gate;
  }
  // 2. the control function (run even while gated by transient reasons, so estimators keep up)
  const bool can_run = self != nullptr && self->visible && slot.latched == GateReason::None;
  if (can_run) {
    if (!slot.reset_done) {
      control::ResetContext ctx;
      ctx.self = slot.setup.id;
      for (const auto& [id, s] : slots_) {
        ctx.group.push_back(id);
      }
      ctx.initial_pose = self->pose;
      ctx.arena = &experiment_.vision.arena;
      ctx.seed = experiment_.simulation.seed * 1000003ULL + static_cast<std::uint64_t>(slot.setup.id.value);
      slot.function->reset(ctx);
      slot.reset_done = true;
    }
    control::ControlInput in;
    in.self = slot.setup.id;
    in.step = control_step_;
    in.t_s = t_s;
    in.dt_s = dt_s;
    in.pose = self->pose;
    in.velocity = self->velocity;
    in.neighbours = channel_.view(slot.setup.id, t_s, slot.scope);
    in.inbox = channel_.inbox(slot.setup.id, t_s);
    in.arena = &experiment_.vision.arena;
    in.group_size = slots_.size();
    in.lookahead_m = slot.setup.lookahead_m;
    control::StepOutcome step = control::runControlStep(*slot.function, in, slot.setup.controller);
    for (auto& line : step.dropped_messages) {
      events_.push_back({snapshot.stamp, slot.setup.id, "message_dropped", std::move(line)});
    }
    out.command = step.output.command;
    out.diagnostics = std::move(step.output.diagnostics);
    outbox = std::move(step.output.outbox);
    if (step.fault != control::StepFault::none) {
      slot.latched = step.fault == control::StepFault::threw ? GateReason::ControllerError : GateReason::NonFinite;
      gate = slot.latched;
      detail = step.detail;
    }
  }
  // 3. adapter: command -> wheel speeds (feedback linearisation of the point ahead)
  if (gate == GateReason::None && slot.manual) {
    out.command = control::Command::wheels(slot.manual->left_steps_s, slot.manual->right_steps_s);
    out.wheels = control::saturateWheels(*slot.manual, geometry_.max_speed_steps_s);
  } else if (gate == GateReason::None) {
    using control::CommandKind;
    const double theta = self->pose.theta_rad;
    switch (out.command.kind) {
      case CommandKind::Velocity:
        out.wheels = control::pointVelocityToWheels(out.command.planar, theta, slot.setup.lookahead_m, geometry_);
        break;
      case CommandKind::Acceleration:
        // Hardware has no force input: integrate the acceleration over one period onto the measured velocity.
        out.wheels = control::pointVelocityToWheels(self->velocity.linear() + out.command.planar * dt_s, theta,
                                                    slot.setup.lookahead_m, geometry_);
        break;
      case CommandKind::Unicycle:
        out.wheels =
            control::saturateWheels(control::unicycleToWheels({out.command.v_m_s, out.command.omega_rad_s}, geometry_),
                                    geometry_.max_speed_steps_s);
        break;
      case CommandKind::WheelSpeeds:
        out.wheels =
            control::saturateWheels({out.command.left_steps_s, out.command.right_steps_s}, geometry_.max_speed_steps_s);
        break;
    }
  } else {
    out.wheels = {};
  }
  out.gate = gate;
  gateEvent(slot, gate, snapshot.stamp, detail);
  return out;
}

std::optional<TickResult> ControlLoop::process(const WorldSnapshot& snapshot,
                                               const std::map<RobotId, LinkHealth>& links) {
  const double t = toSeconds(snapshot.stamp);
  if (next_tick_s_ && t + 1e-9 < *next_tick_s_) {
    return std::nullopt;
  }
  const double dt = last_tick_s_ ? t - *last_tick_s_ : period_s_;
  last_tick_s_ = t;
  next_tick_s_ = next_tick_s_ ? *next_tick_s_ + period_s_ : t + period_s_;
  if (*next_tick_s_ <= t) {
    next_tick_s_ = t + period_s_;  // fell behind: do not try to catch up with a burst
  }
  // What the camera measured, shared through the emulated channel.
  std::vector<RobotObservation> measured;
  for (const auto& obs : snapshot.robots) {
    if (slots_.count(obs.id) != 0) {
      measured.push_back(obs);
    }
  }
  channel_.publish(t, measured);
  TickResult result;
  result.stamp = snapshot.stamp;
  result.sequence = snapshot.sequence;
  result.control_step = control_step_;
  std::vector<std::pair<RobotId, std::vector<control::OutgoingMessage>>> outboxes;
  for (auto& [id, slot] : slots_) {
    const auto link_it = links.find(id);
    const LinkHealth link = link_it == links.end() ? LinkHealth::Ready : link_it->second;
    std::vector<control::OutgoingMessage> outbox;
    result.commands.push_back(stepRobot(slot, snapshot, snapshot.find(id), dt, link, outbox));
    if (!outbox.empty()) {
      outboxes.emplace_back(id, std::move(outbox));
    }
  }
  for (const auto& [id, outbox] : outboxes) {
    channel_.send(id, t, outbox);
  }
  std::vector<Vec2> seen;
  for (const auto& obs : measured) {
    if (obs.visible) {
      seen.push_back(obs.pose.position());
    }
  }
  if (seen.size() >= 2) {
    result.sensing_lambda2 =
        control::fiedler(control::laplacian(control::diskAdjacency(seen, experiment_.channel.sensing_range_m))).lambda2;
  }
  ++control_step_;
  return result;
}

}  // namespace morepucks::app
