// SPDX-License-Identifier: GPL-3.0-or-later
// A run's closest approaches, from the pairs near the minima (see closest_approach.hpp).
#include "morepucks/sim/closest_approach.hpp"

#include <algorithm>
#include <cmath>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::sim {

namespace {

Vec2 controlledPoint(const SimRobot& r) {
  const Pose2D& p = r.body.pose();
  const double l = r.body.config().controlledPointOffset_m();
  return {p.x_m + l * std::cos(p.theta_rad), p.y_m + l * std::sin(p.theta_rad)};
}

}  // namespace

void ClosestApproach::update(const std::vector<SimRobot>& robots, double t_s, WorkerPool& pool) {
  if (!pairsStillCover(robots)) {
    ++full_checks_;
    fullCheck(robots, t_s, pool);
  }
  if (have_pairs_) {
    measurePairs(robots, t_s);
  }
}

bool ClosestApproach::pairsStillCover(const std::vector<SimRobot>& robots) const {
  if (!have_pairs_ || checked_at_.size() != robots.size()) {
    return false;
  }
  // A pair left out was farther apart than a range at the check; it is closer now by at most the
  // two robots' moves since (for controlled points: plus each lookahead times its turn, the chord
  // being shorter than the arc).
  double body_move = 0.0;
  double point_move = 0.0;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const SimRobot& r = robots[i];
    if (r.active != checked_at_[i].has_value()) {
      return false;  // the group changed
    }
    if (!r.active) {
      continue;
    }
    const Pose2D& p = r.body.pose();
    const Pose2D& q = *checked_at_[i];
    const double d = std::sqrt(squaredNorm(p.position() - q.position()));
    body_move = std::max(body_move, d);
    point_move = std::max(
        point_move, d + r.body.config().controlledPointOffset_m() * std::abs(wrapToPi(p.theta_rad - q.theta_rad)));
  }
  const double rounding = 1e-12;
  return 2.0 * body_move + rounding <= body_range_m_ - body_min_m_ &&
         2.0 * point_move + rounding <= point_range_m_ - point_min_m_;
}

void ClosestApproach::fullCheck(const std::vector<SimRobot>& robots, double t_s, WorkerPool& pool) {
  bodies_.clear();
  points_.clear();
  robot_of_.clear();
  double lookahead = 0.0;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    if (robots[i].active) {
      lookahead = std::max(lookahead, robots[i].body.config().controlledPointOffset_m());
      bodies_.push_back(robots[i].body.pose().position());
      points_.push_back(controlledPoint(robots[i]));
      robot_of_.push_back(i);
    }
  }
  have_pairs_ = false;
  checked_at_.clear();
  if (bodies_.size() < 2) {
    return;
  }
  if (!std::isfinite(body_min_m_) || !std::isfinite(point_min_m_)) {
    offer(minimumPairDistance(bodies_, grid_), minimumPairDistance(points_, grid_), t_s);  // the first: everything
  }
  // Every pair within the margin of either minimum (two controlled points are at least their
  // centres' distance less both lookaheads apart, so one grid of the centres finds both kinds),
  // with a hair of slack over the rounding of squared distances.
  body_range_m_ = body_min_m_ + margin_m_;
  point_range_m_ = point_min_m_ + margin_m_;
  const double body2 = body_range_m_ * body_range_m_ * (1.0 + 1e-9);
  const double point2 = point_range_m_ * point_range_m_ * (1.0 + 1e-9);
  // (cells of the range even far below the robots' spacing: a cluster in contact must not share a
  // few coarse cells)
  grid_.assign(bodies_, std::max(body_range_m_, point_range_m_ + 2.0 * lookahead), 128.0);
  const std::size_t rows = grid_.columns() == 0 ? 1 : grid_.rows();
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> found(pool.threads());
  pool.forEachSlice(
      rows,
      [&](std::size_t k, std::size_t begin, std::size_t end) {
        auto& out = found[k];
        grid_.forEachCandidatePair(
            [&](std::size_t a, std::size_t b) {
              if (squaredNorm(bodies_[b] - bodies_[a]) <= body2 || squaredNorm(points_[b] - points_[a]) <= point2) {
                out.emplace_back(a, b);
              }
            },
            begin, end);
      },
      128);  // (rows: a few hundred microseconds of work before a helper is worth waking)
  // The pairs as indices into the robots they involve.
  std::vector<std::size_t> slot(bodies_.size(), bodies_.size());
  listed_.clear();
  pairs_.clear();
  const auto slotOf = [&](std::size_t k) {
    if (slot[k] == bodies_.size()) {
      slot[k] = listed_.size();
      listed_.push_back(robot_of_[k]);
    }
    return slot[k];
  };
  for (const auto& slice : found) {
    for (const auto& [a, b] : slice) {
      pairs_.emplace_back(slotOf(a), slotOf(b));
    }
  }
  for (const auto& r : robots) {
    checked_at_.push_back(r.active ? std::optional<Pose2D>(r.body.pose()) : std::nullopt);
  }
  have_pairs_ = true;
}

void ClosestApproach::measurePairs(const std::vector<SimRobot>& robots, double t_s) {
  listed_bodies_.clear();
  listed_points_.assign(listed_.size(), Vec2{std::numeric_limits<double>::quiet_NaN(), 0.0});  // (NaN: not yet)
  for (const std::size_t i : listed_) {
    listed_bodies_.push_back(robots[i].body.pose().position());
  }
  const auto pointOf = [&](std::size_t k) {
    if (std::isnan(listed_points_[k].x)) {
      listed_points_[k] = controlledPoint(robots[listed_[k]]);
    }
    return listed_points_[k];
  };
  // Only a pair that could beat a minimum pays for its exact distance (and its controlled points:
  // theirs is at least the centres' less both lookaheads); the squared tests have a hair of slack.
  const double slack = 1.0 + 1e-9;
  for (const auto& [a, b] : pairs_) {
    const double b2 = squaredNorm(listed_bodies_[b] - listed_bodies_[a]);
    if (b2 <= body_min_m_ * body_min_m_ * slack) {
      offer(distance(listed_bodies_[a], listed_bodies_[b]), point_min_m_, t_s);
    }
    const double reach = point_min_m_ + robots[listed_[a]].body.config().controlledPointOffset_m() +
                         robots[listed_[b]].body.config().controlledPointOffset_m();
    if (b2 <= reach * reach * slack) {
      const Vec2 pa = pointOf(a);
      const Vec2 pb = pointOf(b);
      if (squaredNorm(pb - pa) <= point_min_m_ * point_min_m_ * slack) {
        offer(body_min_m_, distance(pa, pb), t_s);
      }
    }
  }
}

void ClosestApproach::offer(double body_m, double point_m, double t_s) {
  if (body_m < body_min_m_) {
    body_min_m_ = body_m;
    body_at_s_ = t_s;
  }
  point_min_m_ = std::min(point_min_m_, point_m);
}

}  // namespace morepucks::sim
