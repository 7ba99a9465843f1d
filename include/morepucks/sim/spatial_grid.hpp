// SPDX-License-Identifier: GPL-3.0-or-later
// Fixed-radius neighbourhood queries over a set of points with a uniform grid: which points lie
// within range_m of a position, with exactly the answer (and order) of testing every point.
#pragma once

#include <algorithm>
#include <cmath>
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
  /// (`cells_per_point`: how many cells per point the grid may have before its cells grow; more
  /// suits pair searches at a range far below the points' spacing.)
  void assign(const std::vector<Vec2>& points, double range_m, double cells_per_point = 16.0);

  /// Indices i, ascending, of the points with distance(p, points[i]) <= range_m. `out` is cleared
  /// first (pass the same vector again to reuse its storage).
  void query(Vec2 p, std::vector<std::size_t>& out) const;
  std::vector<std::size_t> query(Vec2 p) const;

  double range_m() const { return range_m_; }
  std::size_t size() const { return points_.size(); }
  /// Calls visit(i, j) for every pair i < j of the points in the same or neighbouring cells, each
  /// pair once and in no useful order: every pair within range_m among them (cells are at least the
  /// range), without a query's sorting and lists; with no cells, every pair of finite points.
  /// (Within rows [row_begin, row_end) of cells only, for slices on several threads: the pairs of
  /// a cell with its right and upper neighbours belong to its row.)
  template <typename Visit>
  void forEachCandidatePair(Visit&& visit, std::size_t row_begin = 0,
                            std::size_t row_end = static_cast<std::size_t>(-1)) const;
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
  std::vector<std::size_t> occupied_;    ///< the cells holding a point, ascending
};

/// distance(p, q) <= range_m, the exact test (a correctly rounded hypot), decided on the squared
/// distance but within a relative 1e-9 of the range, far wider than either's rounding.
struct WithinRange {
  explicit WithinRange(double range_m)
      : range(range_m), below(range_m * range_m * (1.0 - 1e-9)), above(range_m * range_m * (1.0 + 1e-9)) {}
  bool operator()(Vec2 p, Vec2 q) const {
    const double dx = p.x - q.x;
    const double dy = p.y - q.y;
    const double d2 = dx * dx + dy * dy;
    return d2 <= below || (d2 <= above && std::hypot(dx, dy) <= range);
  }
  double range;
  double below;
  double above;
};

template <typename Visit>
void SpatialGrid::forEachCandidatePair(Visit&& visit, std::size_t row_begin, std::size_t row_end) const {
  if (columns_ == 0) {
    if (row_begin > 0) {
      return;  // (no cells: one row, the first slice's)
    }
    for (std::size_t i = 0; i < points_.size(); ++i) {
      for (std::size_t j = i + 1; j < points_.size(); ++j) {
        if (isFinite(points_[i]) && isFinite(points_[j])) {
          visit(i, j);
        }
      }
    }
    return;
  }
  const auto pair = [&](std::size_t a, std::size_t b) { a < b ? visit(a, b) : visit(b, a); };
  // The occupied cells of those rows (ascending), each with its right and upper neighbours.
  const auto first = std::lower_bound(occupied_.begin(), occupied_.end(), row_begin * columns_);
  const auto last = row_end >= rows_ ? occupied_.end() : std::lower_bound(first, occupied_.end(), row_end * columns_);
  for (auto it = first; it != last; ++it) {
    {
      const std::size_t cell = *it;
      const std::size_t r = cell / columns_;
      const std::size_t c = cell % columns_;
      const std::size_t b0 = cell_start_[cell];
      const std::size_t b1 = cell_start_[cell + 1];
      for (std::size_t k = b0; k < b1; ++k) {
        for (std::size_t m = k + 1; m < b1; ++m) {
          visit(items_[k], items_[m]);  // ascending within a cell
        }
      }
      // Half of the neighbours: right, and the row above from left to right.
      const auto with = [&](std::size_t other) {
        for (std::size_t k = b0; k < b1; ++k) {
          for (std::size_t m = cell_start_[other]; m < cell_start_[other + 1]; ++m) {
            pair(items_[k], items_[m]);
          }
        }
      };
      if (c + 1 < columns_) {
        with(cell + 1);
      }
      if (r + 1 < rows_) {
        const std::size_t up = cell + columns_;
        if (c > 0) {
          with(up - 1);
        }
        with(up);
        if (c + 1 < columns_) {
          with(up + 1);
        }
      }
    }
  }
}

/// The smallest distance between two of `points` (infinity with fewer than two), exactly as testing
/// every pair gives it, through `grid`: pairs are looked up within a range that starts at
/// `start_range_m` and doubles until a pair is found, so a group closer than the start range costs
/// O(N) at a given density. `grid` is scratch storage, reused between calls.
double minimumPairDistance(const std::vector<Vec2>& points, SpatialGrid& grid, double start_range_m = 0.25);

}  // namespace morepucks::sim
