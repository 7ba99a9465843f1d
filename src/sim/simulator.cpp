// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/sim/simulator.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "morepucks/control/control_step.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::sim {

Simulator::Simulator(const Scenario& scenario)
    : scenario_(scenario), channel_(scenario.channel, scenario.seed * 2 + 1), noise_rng_(scenario.seed * 2 + 2) {
  steps_per_control_ =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(scenario_.control_period_s / scenario_.dt_s)));
  const auto& registry = control::ControllerRegistry::instance();
  std::vector<RobotId> group;
  for (const auto& spec : scenario_.robots) {
    group.push_back(spec.id);
  }
  std::sort(group.begin(), group.end());
  robots_.reserve(scenario_.robots.size());
  for (const auto& spec : scenario_.robots) {
    SimRobot r{spec,
               RobotBody(spec.model, spec.initial_pose),
               registry.create(spec.controller, spec.params),
               registry.find(spec.controller)->scope,
               control::Command{},
               {},
               false,
               {}};
    control::ResetContext ctx{spec.id, group, spec.initial_pose, &scenario_.arena,
                              scenario_.seed * 1000003ULL + static_cast<std::uint64_t>(spec.id.value)};
    r.controller->reset(ctx);
    robots_.push_back(std::move(r));
  }
}

Pose2D Simulator::measure(const Pose2D& truth) {
  Pose2D p = truth;
  if (scenario_.noise.measurement_position_m > 0.0) {
    p.x_m += scenario_.noise.measurement_position_m * normal_(noise_rng_);
    p.y_m += scenario_.noise.measurement_position_m * normal_(noise_rng_);
  }
  if (scenario_.noise.measurement_theta_rad > 0.0) {
    p.theta_rad = wrapToPi(p.theta_rad + scenario_.noise.measurement_theta_rad * normal_(noise_rng_));
  }
  return p;
}

void Simulator::controlTick() {
  const double t = time_s();
  const double dt = controlPeriod_s();
  // 1. what the sensors measure now
  std::vector<RobotObservation> measured;
  measured.reserve(robots_.size());
  for (const auto& r : robots_) {
    measured.push_back({r.spec.id, measure(r.body.pose()), r.body.twist(), true, 0.0});
  }
  channel_.publish(t, measured);
  // 2. every controller sees its neighbourhood and the messages that arrived
  std::vector<std::vector<control::OutgoingMessage>> outboxes(robots_.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    auto& r = robots_[i];
    if (r.halted) {
      continue;
    }
    control::ControlInput in;
    in.self = r.spec.id;
    in.step = control_steps_;
    in.t_s = t;
    in.dt_s = dt;
    in.pose = measured[i].pose;
    in.velocity = measured[i].velocity;
    in.neighbours = channel_.view(r.spec.id, t, r.scope);
    in.inbox = channel_.inbox(r.spec.id, t);
    in.arena = &scenario_.arena;
    in.group_size = robots_.size();
    in.lookahead_m = r.body.config().kind == ModelKind::Epuck ? r.body.config().lookahead_m : 0.0;
    control::StepOutcome step = control::runControlStep(*r.controller, in, r.spec.controller);
    for (auto& line : step.dropped_messages) {
      events_.push_back({t, r.spec.id, "message_dropped", std::move(line)});
    }
    if (step.fault != control::StepFault::none) {
      r.halted = true;
      r.halt_reason = step.detail;
      events_.push_back({t, r.spec.id, control::toString(step.fault), r.halt_reason + "; robot stopped"});
      r.body.halt();
      continue;
    }
    r.last_command = step.output.command;
    r.diagnostics = std::move(step.output.diagnostics);
    r.body.applyCommand(step.output.command, dt);
    outboxes[i] = std::move(step.output.outbox);
  }
  // 3. messages leave after everybody stepped: delivery never depends on stepping order
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    if (!outboxes[i].empty()) {
      channel_.send(robots_[i].spec.id, t, outboxes[i]);
    }
  }
  ++control_steps_;
  if (scenario_.stop_spread_below_m && spread() < *scenario_.stop_spread_below_m) {
    stop_condition_met_ = true;
  }
}

void Simulator::resolveCollisions() {
  // Sweep and prune along x: robots stay nearly sorted between steps, so the insertion sort is
  // linear and only pairs closer than the largest diameter in x are examined.
  const std::size_t n = robots_.size();
  if (sweep_order_.size() != n) {
    sweep_order_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      sweep_order_[i] = i;
    }
  }
  const auto x_of = [&](std::size_t i) { return robots_[i].body.pose().x_m; };
  for (std::size_t k = 1; k < n; ++k) {
    const std::size_t idx = sweep_order_[k];
    const double x = x_of(idx);
    std::size_t m = k;
    while (m > 0 && x_of(sweep_order_[m - 1]) > x) {
      sweep_order_[m] = sweep_order_[m - 1];
      --m;
    }
    sweep_order_[m] = idx;
  }
  double max_radius = 0.0;
  for (const auto& r : robots_) {
    max_radius = std::max(max_radius, r.body.config().body_radius_m);
  }
  // Discs push each other apart symmetrically, then walls and obstacles push them back in.
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = sweep_order_[a];
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::size_t j = sweep_order_[b];
      const Vec2 pi = robots_[i].body.pose().position();
      const Vec2 pj = robots_[j].body.pose().position();
      if (pj.x - pi.x >= 2.0 * max_radius) {
        break;
      }
      const double need = robots_[i].body.config().body_radius_m + robots_[j].body.config().body_radius_m;
      const Vec2 d = pj - pi;
      const double n2 = squaredNorm(d);
      if (n2 >= need * need) {
        continue;
      }
      const double dist = std::sqrt(n2);
      const Vec2 dir = dist > 1e-12 ? d / dist : Vec2{1.0, 0.0};
      const Vec2 push = dir * (0.5 * (need - dist));
      robots_[i].body.setPosition(pi - push);
      robots_[j].body.setPosition(pj + push);
    }
  }
  for (auto& r : robots_) {
    const Vec2 p = r.body.pose().position();
    const Vec2 q = scenario_.arena.pushOut(p, r.body.config().body_radius_m);
    if (q != p) {
      r.body.setPosition(q);
    }
  }
}

void Simulator::step() {
  if (steps_ % steps_per_control_ == 0) {
    controlTick();
  }
  const double dt = scenario_.dt_s;
  const bool process_noise =
      scenario_.noise.process_position_m_sqrt_s > 0.0 || scenario_.noise.process_theta_rad_sqrt_s > 0.0;
  const double sq = std::sqrt(dt);
  for (auto& r : robots_) {
    r.body.advance(dt);
    if (process_noise) {
      Pose2D p = r.body.pose();
      p.x_m += scenario_.noise.process_position_m_sqrt_s * sq * normal_(noise_rng_);
      p.y_m += scenario_.noise.process_position_m_sqrt_s * sq * normal_(noise_rng_);
      p.theta_rad = wrapToPi(p.theta_rad + scenario_.noise.process_theta_rad_sqrt_s * sq * normal_(noise_rng_));
      r.body.setPose(p);
    }
  }
  if (scenario_.collisions) {
    resolveCollisions();
  }
  ++steps_;
}

void Simulator::runUntil(double t_s) {
  while (!finished() && time_s() + 0.5 * scenario_.dt_s < t_s) {
    step();
  }
}

bool Simulator::finished() const {
  return stop_condition_met_ || time_s() + 0.5 * scenario_.dt_s >= scenario_.duration_s;
}

WorldSnapshot Simulator::truth() const {
  WorldSnapshot s;
  s.stamp = fromSeconds(time_s());
  s.sequence = steps_;
  for (const auto& r : robots_) {
    s.robots.push_back({r.spec.id, r.body.pose(), r.body.twist(), true, 0.0});
  }
  return s;
}

std::vector<SimEvent> Simulator::takeEvents() {
  std::vector<SimEvent> out;
  out.swap(events_);
  return out;
}

double Simulator::spread() const {
  std::vector<Vec2> pts;
  pts.reserve(robots_.size());
  for (const auto& r : robots_) {
    pts.push_back(r.body.pose().position());
  }
  return morepucks::spread(pts);
}

double Simulator::minimumDistance() const {
  std::vector<Vec2> pts;
  pts.reserve(robots_.size());
  for (const auto& r : robots_) {
    pts.push_back(r.body.pose().position());
  }
  return minimumPairwiseDistance(pts);
}

}  // namespace morepucks::sim
