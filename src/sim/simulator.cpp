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

namespace {

/// The least number of bodies in a strip of the collision sweep (resolveCollisions).
constexpr std::size_t kStripBodies = 512;

}  // namespace

Simulator::Simulator(const Scenario& scenario, std::size_t threads)
    : scenario_(scenario),
      channel_(scenario.channel, scenario.seed * 2 + 1),
      noise_rng_(scenario.seed * 2 + 2),
      proximity_rng_(scenario.seed * 2 + 3),
      pool_(std::make_unique<WorkerPool>(threads)) {
  steps_per_control_ =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(scenario_.control_period_s / scenario_.dt_s)));
  for (const auto& spec : scenario_.robots) {
    group_.push_back(spec.id);
  }
  std::sort(group_.begin(), group_.end());
  robots_.reserve(scenario_.robots.size());
  for (const auto& spec : scenario_.robots) {
    robots_.emplace_back(spec, scenario_.safety_filter);
  }
  updateGroup();
}

void Simulator::activate(SimRobot& r, double t_s) {
  r.body = RobotBody(r.spec.model, r.spec.initial_pose);
  sweep_order_.clear();
  r.active = true;
  r.waiting_for_spot = false;
  r.joined_at_s = t_s;
  control::ResetContext ctx{r.spec.id, group_, r.spec.initial_pose, &scenario_.arena,
                            scenario_.seed * 1000003ULL + static_cast<std::uint64_t>(r.spec.id.value)};
  ctx.t_s = t_s;
  ctx.geometry = &scenario_.geometry;
  r.control->reset(ctx);
  if (t_s > 0.0) {
    events_.push_back({fromSeconds(t_s), r.spec.id, EventKind::robot_joined,
                       fmt::format("robot {} joins at ({:.3f}, {:.3f}) m", r.spec.id.value, r.spec.initial_pose.x_m,
                                   r.spec.initial_pose.y_m)});
  }
}

bool Simulator::spotFree(const SimRobot& r) const {
  for (const auto& o : robots_) {
    if (o.active && &o != &r &&
        distance(o.body.pose().position(), r.spec.initial_pose.position()) <
            o.body.config().body_radius_m + r.spec.model.body_radius_m) {
      return false;
    }
  }
  return true;
}

void Simulator::updateGroup() {
  const double t = time_s();
  const double eps = 0.5 * scenario_.dt_s;
  for (auto& r : robots_) {
    if (r.active && r.spec.active_until_s && t + eps >= *r.spec.active_until_s) {
      r.active = false;
      r.left = true;
      r.left_at_s = t;
      sweep_order_.clear();
      channel_.remove(r.spec.id);
      events_.push_back(
          {fromSeconds(t), r.spec.id, EventKind::robot_left, fmt::format("robot {} leaves", r.spec.id.value)});
    } else if (!r.active && !r.left && t + eps >= r.spec.active_from_s) {
      // The robots there from the start may overlap (the collisions separate them); a robot that
      // joins later waits for its spot.
      if (r.spec.active_from_s <= 0.0 || spotFree(r)) {
        activate(r, t);
      } else if (!r.waiting_for_spot) {
        r.waiting_for_spot = true;
        events_.push_back({fromSeconds(t), r.spec.id, EventKind::join_delayed,
                           fmt::format("robot {} cannot join yet: its start spot ({:.3f}, {:.3f}) m is occupied",
                                       r.spec.id.value, r.spec.initial_pose.x_m, r.spec.initial_pose.y_m)});
      }
    }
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

std::vector<std::optional<ProximityReadings>> Simulator::emulateProximity() {
  std::vector<std::optional<ProximityReadings>> out(robots_.size());
  const auto reads = [](const SimRobot& r) {
    return r.active && r.body.config().kind == ModelKind::epuck && r.control->readsProximity();
  };
  if (!scenario_.proximity.enabled || std::none_of(robots_.begin(), robots_.end(), reads)) {
    return out;  // (the ray casts are most of a large swarm's sensing: only for controllers that read them)
  }
  // A sweep along x finds the robots within a sensor's reach: near-linear in the group size.
  proximity_order_.clear();
  double max_radius = 0.0;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    if (robots_[i].active) {
      proximity_order_.push_back(i);
      max_radius = std::max(max_radius, robots_[i].body.config().body_radius_m);
    }
  }
  const auto x_of = [&](std::size_t i) { return robots_[i].body.pose().x_m; };
  std::sort(proximity_order_.begin(), proximity_order_.end(),
            [&](std::size_t a, std::size_t b) { return x_of(a) < x_of(b); });
  // The readings in slices (threads), then their noise in the sweep's order (one generator).
  pool_->forEach(proximity_order_.size(), [&](std::size_t begin, std::size_t end) {
    std::vector<ProximityTarget> others;
    for (std::size_t a = begin; a < end; ++a) {
      const SimRobot& r = robots_[proximity_order_[a]];
      if (!reads(r)) {
        continue;  // (still a body the others' sensors see)
      }
      const double radius = r.body.config().body_radius_m;
      const double reach = scenario_.proximity.reach_m(radius) + max_radius;
      others.clear();
      const double x = r.body.pose().x_m;
      const auto consider = [&](std::size_t b) {
        const SimRobot& o = robots_[proximity_order_[b]];
        // (squared, with a margin: emulateProximity keeps only what is within its reach)
        if (squaredNorm(o.body.pose().position() - r.body.pose().position()) < (reach + 1e-9) * (reach + 1e-9)) {
          others.push_back({o.body.pose().position(), o.body.config().body_radius_m});
        }
      };
      for (std::size_t b = a; b-- > 0 && x - x_of(proximity_order_[b]) < reach;) {
        consider(b);
      }
      for (std::size_t b = a + 1; b < proximity_order_.size() && x_of(proximity_order_[b]) - x < reach; ++b) {
        consider(b);
      }
      out[proximity_order_[a]] =
          sim::emulateProximity(r.body.pose(), radius, scenario_.arena, others, scenario_.proximity);
    }
  });
  for (const std::size_t i : proximity_order_) {
    if (out[i]) {
      addProximityNoise(*out[i], scenario_.proximity, proximity_rng_);
    }
  }
  return out;
}

void Simulator::controlTick() {
  // The control tick's time, rounded to the nanosecond like a camera stamp: the experiment loop fed
  // the same poses computes the same dt.
  const Timestamp stamp = fromSeconds(time_s());
  const double t = toSeconds(stamp);
  const double dt = last_tick_ ? toSeconds(stamp - *last_tick_) : controlPeriod_s();
  last_tick_ = stamp;
  // 1. what the sensors measure now, and the velocity estimates from it
  std::vector<RobotObservation> measured;
  std::vector<SimRobot*> present;
  for (auto& r : robots_) {
    if (r.active) {
      const Pose2D p = measure(r.body.pose());
      measured.push_back({r.spec.id, p, r.control->observe(stamp, p), true, 0.0});
      present.push_back(&r);
    }
  }
  channel_.publish(t, measured);
  last_measured_ = measured;
  active_ids_ = activeIds();
  const auto proximity = emulateProximity();
  // 2. every controller sees its neighbourhood and the messages that arrived
  stepControllers(present, measured, proximity, t, dt);
  ++control_steps_;
  if (scenario_.stop_spread_below_m && spread() < *scenario_.stop_spread_below_m) {
    stop_condition_met_ = true;
  }
}

void Simulator::stepControllers(const std::vector<SimRobot*>& present, const std::vector<RobotObservation>& measured,
                                const std::vector<std::optional<ProximityReadings>>& proximity, double t, double dt) {
  const std::size_t n = present.size();
  // What each robot perceives, on this thread (inboxes, and views that draw losses); the local
  // views that draw nothing are taken in the slices.
  const bool shareable = channel_.viewsShareable() && std::isfinite(scenario_.channel.sensing_range_m);
  if (shareable) {
    channel_.prepareViews(t);
  }
  std::vector<control::ControlInput> inputs(n);
  std::vector<char> view_later(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    SimRobot& r = *present[i];
    if (r.halted) {
      continue;
    }
    const control::ViewScope scope = r.control->scope();
    view_later[i] = shareable && scope == control::ViewScope::neighbourhood ? 1 : 0;
    control::ControlInput& in = inputs[i];
    in = view_later[i] != 0 ? channel_.perceiveAllButView(measured[i], t) : channel_.perceive(measured[i], t, scope);
    in.step = control_steps_;
    in.dt_s = dt;
    in.arena = &scenario_.arena;
    in.group_size = robots_.size();
    in.active = active_ids_;
    in.proximity = proximity[static_cast<std::size_t>(present[i] - robots_.data())];
  }
  std::vector<std::optional<control::ControlResult>> results(n);
  pool_->forEach(
      n,
      [&](std::size_t begin, std::size_t end) {
        std::vector<std::size_t> scratch;
        for (std::size_t i = begin; i < end; ++i) {
          SimRobot& r = *present[i];
          if (r.halted) {
            continue;
          }
          if (view_later[i] != 0) {
            inputs[i].neighbours = channel_.sharedView(r.spec.id, t, scratch);
          }
          results[i] = r.control->step(std::move(inputs[i]));
        }
      },
      16);
  // What the steps hand back, in robot order.
  std::vector<std::vector<control::OutgoingMessage>> outboxes(n);
  for (std::size_t i = 0; i < n; ++i) {
    SimRobot& r = *present[i];
    if (!results[i]) {
      continue;
    }
    control::ControlResult& res = *results[i];
    for (auto& line : res.step.dropped_messages) {
      events_.push_back({fromSeconds(t), r.spec.id, EventKind::message_dropped, std::move(line)});
    }
    r.diagnostics = std::move(res.step.output.diagnostics);
    if (res.filter_infeasible_began) {
      events_.push_back({fromSeconds(t), r.spec.id, EventKind::safety_filter_infeasible,
                         "safety filter: no command keeps every barrier; the least-violating one is sent"});
    }
    if (res.step.fault != control::StepFault::none) {
      r.halted = true;
      r.halt_reason = res.step.detail;
      events_.push_back({fromSeconds(t), r.spec.id, control::eventKindOf(res.step.fault),
                         r.halt_reason + "; robot stopped", r.halt_reason});
      r.body.halt();
      continue;
    }
    r.last_command = res.step.output.command;
    r.last_actuation = res.actuation;
    r.body.apply(res.actuation);
    outboxes[i] = std::move(res.step.output.outbox);
  }
  // 3. messages leave after everybody stepped: delivery never depends on stepping order
  for (std::size_t i = 0; i < n; ++i) {
    if (!outboxes[i].empty()) {
      channel_.send(present[i]->spec.id, t, outboxes[i]);
    }
  }
}

void Simulator::resolveCollisions() {
  // Sweep and prune along x over the active robots: they stay nearly sorted between steps, so the
  // insertion sort is linear and only pairs closer than the largest diameter in x are examined.
  // The bodies are gathered in the sweep's order first: one contiguous pass instead of a jump
  // through the robots for every pair.
  std::size_t n = 0;
  for (const auto& r : robots_) {
    n += r.active ? 1 : 0;
  }
  if (sweep_order_.size() != n) {
    sweep_order_.clear();
    for (std::size_t i = 0; i < robots_.size(); ++i) {
      if (robots_[i].active) {
        sweep_order_.push_back(i);
      }
    }
  }
  sweep_.resize(n);
  double max_radius = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const SimRobot& r = robots_[sweep_order_[k]];
    sweep_[k] = {r.body.pose().position(), r.body.config().body_radius_m, false};
    max_radius = std::max(max_radius, sweep_[k].radius_m);
  }
  for (std::size_t k = 1; k < n; ++k) {
    const std::size_t idx = sweep_order_[k];
    const SweepBody body = sweep_[k];
    std::size_t m = k;
    while (m > 0 && sweep_[m - 1].p.x > body.p.x) {
      sweep_order_[m] = sweep_order_[m - 1];
      sweep_[m] = sweep_[m - 1];
      --m;
    }
    sweep_order_[m] = idx;
    sweep_[m] = body;
  }
  // Discs push each other apart symmetrically (in the sweep's order, each pair from where the
  // earlier pushes left it), then walls and obstacles push them back in.
  const auto pairsFrom = [&](std::size_t first, std::size_t last) {
    for (std::size_t a = first; a < last; ++a) {
      SweepBody& bi = sweep_[a];
      for (std::size_t b = a + 1; b < n; ++b) {
        SweepBody& bj = sweep_[b];
        if (bj.p.x - bi.p.x >= 2.0 * max_radius) {
          break;
        }
        const double need = bi.radius_m + bj.radius_m;
        if (std::abs(bj.p.y - bi.p.y) >= need) {
          continue;  // (apart in y: most pairs of the x-sweep in a wide arena, and no push)
        }
        const Vec2 push = halfSeparation(bi.p, bj.p, need);
        if (push.x == 0.0 && push.y == 0.0) {
          continue;
        }
        bi.p = bi.p - push;
        bj.p = bj.p + push;
        bi.moved = bj.moved = true;
      }
    }
  };
  // A large group in strips along x, cut where the positions say (not the threads): the pairs
  // from even strips first, then from odd ones, strips of one parity at once. A strip's pairs reach
  // at most a diameter into the next strip, which is at least four wide: strips of one parity touch
  // disjoint bodies, and the result is the same on any number of threads. Below two strips'
  // worth of robots: the one sequential sweep.
  strips_.assign(1, 0);
  for (std::size_t k = kStripBodies; k + kStripBodies <= n; ++k) {
    if (k - strips_.back() >= kStripBodies && sweep_[k].p.x - sweep_[strips_.back()].p.x >= 8.0 * max_radius) {
      strips_.push_back(k);
    }
  }
  strips_.push_back(n);
  const std::size_t strips = strips_.size() - 1;
  for (std::size_t parity = 0; parity < std::min<std::size_t>(strips, 2); ++parity) {
    pool_->forEach((strips - parity + 1) / 2,
                   [&](std::size_t begin, std::size_t end) {
                     for (std::size_t i = begin; i < end; ++i) {
                       const std::size_t s = parity + 2 * i;
                       pairsFrom(strips_[s], strips_[s + 1]);
                     }
                   },
                   1);
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (sweep_[k].moved) {
      robots_[sweep_order_[k]].body.setPosition(sweep_[k].p);
    }
  }
  // Each robot on its own: in slices above a few thousand robots.
  pool_->forEach(
      robots_.size(),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
          SimRobot& r = robots_[i];
          if (!r.active) {
            continue;
          }
          const Vec2 p = r.body.pose().position();
          const Vec2 q = scenario_.arena.pushOut(p, r.body.config().body_radius_m);
          if (q != p) {
            r.body.setPosition(q);
          }
        }
      },
      2048);
}

void Simulator::step() {
  if (steps_ % steps_per_control_ == 0) {
    controlTick();
  }
  const double dt = scenario_.dt_s;
  const bool process_noise =
      scenario_.noise.process_position_m_sqrt_s > 0.0 || scenario_.noise.process_theta_rad_sqrt_s > 0.0;
  const double sq = std::sqrt(dt);
  pool_->forEach(
      robots_.size(),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
          if (robots_[i].active) {
            robots_[i].body.advance(dt);
          }
        }
      },
      2048);  // (a robot's motion is tens of nanoseconds: only large groups gain from a helper)
  for (auto& r : robots_) {
    if (!r.active) {
      continue;
    }
    if (process_noise) {  // (after every robot moved: the same draws in the same order)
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
  updateGroup();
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
    if (r.active) {
      s.robots.push_back({r.spec.id, r.body.pose(), r.body.twist(), true, 0.0});
    }
  }
  return s;
}

std::vector<Event> Simulator::takeEvents() {
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

std::vector<RobotId> Simulator::activeIds() const {
  std::vector<RobotId> ids;
  for (const auto& r : robots_) {
    if (r.active) {
      ids.push_back(r.spec.id);
    }
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::vector<Vec2> Simulator::activePositions() const {
  std::vector<Vec2> pts;
  pts.reserve(robots_.size());
  for (const auto& r : robots_) {
    if (r.active) {
      pts.push_back(r.body.pose().position());
    }
  }
  return pts;
}

double Simulator::spread() const {
  return morepucks::spread(activePositions());
}

double Simulator::minimumDistance() const {
  return minimumPairDistance(activePositions(), distance_grid_);
}

}  // namespace morepucks::sim
