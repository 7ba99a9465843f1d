// SPDX-License-Identifier: GPL-3.0-or-later
// A run's closest approaches, of bodies (centre to centre) and of controlled points, tracked after
// every physics step at a cost near-linear in the group: the values of testing every pair at every
// step.
#pragma once

#include <cstddef>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "morepucks/model/types.hpp"
#include "morepucks/sim/simulator.hpp"
#include "morepucks/sim/spatial_grid.hpp"
#include "morepucks/sim/worker_pool.hpp"

namespace morepucks::sim {

/// Keeps the pairs that were within `margin_m` of the minima so far at its last full check (one
/// grid of the centres, its rows in slices on the pool) and, while no robot has moved far enough
/// since for another pair to get below the minima (twice the largest move within the margin left),
/// measures only those pairs: the minima are those of every pair, exactly.
class ClosestApproach {
 public:
  explicit ClosestApproach(double margin_m = 0.01) : margin_m_(margin_m) {}

  /// The active robots as they are after the physics step that ended at t_s.
  void update(const std::vector<SimRobot>& robots, double t_s, WorkerPool& pool);

  double bodies_m() const { return body_min_m_; }   ///< +inf until two robots were present
  double bodiesAt_s() const { return body_at_s_; }  ///< when the bodies' minimum was first reached
  double points_m() const { return point_min_m_; }
  std::size_t fullChecks() const { return full_checks_; }  ///< how many steps searched the whole group

 private:
  /// Whether the last full check's pairs still hold every pair that could beat the minima.
  bool pairsStillCover(const std::vector<SimRobot>& robots) const;
  void fullCheck(const std::vector<SimRobot>& robots, double t_s, WorkerPool& pool);
  /// The pairs' distances now, offered as candidates for the minima.
  void measurePairs(const std::vector<SimRobot>& robots, double t_s);
  void offer(double body_m, double point_m, double t_s);

  double margin_m_;
  double body_min_m_ = std::numeric_limits<double>::infinity();
  double body_at_s_ = 0.0;
  double point_min_m_ = std::numeric_limits<double>::infinity();
  std::size_t full_checks_ = 0;
  // The last full check: every robot's pose then, its ranges, the pairs within them (indices into
  // listed_, the robots in some pair).
  std::vector<std::optional<Pose2D>> checked_at_;
  bool have_pairs_ = false;
  double body_range_m_ = 0.0;
  double point_range_m_ = 0.0;
  std::vector<std::size_t> listed_;
  std::vector<std::pair<std::size_t, std::size_t>> pairs_;
  // Scratch.
  std::vector<Vec2> bodies_;
  std::vector<Vec2> points_;
  std::vector<std::size_t> robot_of_;  ///< bodies_[k] is robots[robot_of_[k]]
  std::vector<Vec2> listed_bodies_;
  std::vector<Vec2> listed_points_;
  SpatialGrid grid_;
};

}  // namespace morepucks::sim
