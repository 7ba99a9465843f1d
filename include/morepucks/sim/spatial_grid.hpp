// SPDX-License-Identifier: GPL-3.0-or-later
// Fixed-radius neighbourhood queries over a set of points with a uniform grid: which points lie
// within range_m of a position, with exactly the answer (and order) of testing every point.
#pragma once

#include <cstddef>
#include <vector>

#include "morepucks/model/types.hpp"

namespace morepucks::sim {

/// Buckets the points into square cells of side range_m (made larger when the points are so spread
/// out that there would be more than about 16 cells per point), spanning their bounding box. A query
/// examines only the cells that a disc of radius range_m can touch, then tests each point there with
/// `distance(p, point) <= range_m`, so the answer is the brute-force one for every input: a query
/// position outside the box (it sees the border cells), non-finite points (never within a finite
/// range of a finite position), and a non-finite query position, an infinite, zero or negative
/// range (these fall back to testing every point). Rebuild it (assign) when points move.
class SpatialGrid {
 public:
  SpatialGrid() = default;
  SpatialGrid(const std::vector<Vec2>& points, double range_m) { assign(points, range_m); }

  /// Rebuilds the grid over new points (reusing its storage: no allocation once it is large enough).
  void assign(const std::vector<Vec2>& points, double range_m);

  /// Indices i, ascending, of the points with distance(p, points[i]) <= range_m. `out` is cleared
  /// first (pass the same vector again to reuse its storage).
  void query(Vec2 p, std::vector<std::size_t>& out) const;
  std::vector<std::size_t> query(Vec2 p) const;

  double range_m() const { return range_m_; }
  std::size_t size() const { return points_.size(); }
  /// Side of a cell (>= range_m; 0 when there are no cells) and the grid's shape.
  double cell_m() const { return cell_m_; }
  std::size_t columns() const { return columns_; }
  std::size_t rows() const { return rows_; }

 private:
  void fill();
  std::size_t column(double x) const;
  std::size_t row(double y) const;
  void bruteForce(Vec2 p, std::vector<std::size_t>& out) const;

  std::vector<Vec2> points_;
  double range_m_ = 0.0;
  double cell_m_ = 0.0;
  Vec2 origin_;
  std::size_t columns_ = 0;
  std::size_t rows_ = 0;
  std::vector<std::size_t> cell_start_;  ///< cell c holds items_[cell_start_[c] .. cell_start_[c + 1])
  std::vector<std::size_t> items_;       ///< point indices, ascending within a cell
  std::vector<std::size_t> cell_of_;     ///< scratch of assign(): each point's cell
};

/// The smallest distance between two of `points` (infinity with fewer than two), exactly as testing
/// every pair gives it, through `grid`: pairs are looked up within a range that starts at
/// `start_range_m` and doubles until a pair is found, so a group closer than the start range costs
/// O(N) at a given density. `grid` is scratch storage, reused between calls.
double minimumPairDistance(const std::vector<Vec2>& points, SpatialGrid& grid, double start_range_m = 0.25);

}  // namespace morepucks::sim
