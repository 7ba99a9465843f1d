// SPDX-License-Identifier: GPL-3.0-or-later
// Uniform-grid fixed-radius neighbourhood queries (a counting sort of the points into cells).
#include "morepucks/sim/spatial_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::sim {

namespace {

/// Cells along one side: floor(extent / cell) + 1, in double so that it cannot overflow.
double cellsAlong(double extent_m, double cell_m) {
  return std::floor(extent_m / cell_m) + 1.0;
}

/// Index of the cell holding coordinate v (clamped to the grid, so outside positions map to the border).
std::size_t cellIndex(double v, double origin, double cell_m, std::size_t count) {
  const double i = std::floor((v - origin) / cell_m);
  return static_cast<std::size_t>(std::clamp(i, 0.0, static_cast<double>(count - 1)));
}

}  // namespace

void SpatialGrid::assign(const std::vector<Vec2>& points, double range_m, double cells_per_point) {
  points_.assign(points.begin(), points.end());
  range_m_ = range_m;
  cell_m_ = 0.0;
  columns_ = 0;
  rows_ = 0;
  occupied_.clear();
  if (!(range_m > 0.0) || !std::isfinite(range_m)) {
    return;  // no cells: every query tests every point
  }
  Vec2 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vec2 hi = -lo;
  for (const Vec2& q : points_) {
    if (isFinite(q)) {
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
    }
  }
  const Vec2 extent = hi - lo;
  if (!isFinite(extent)) {
    return;  // no finite point, or a box too large for doubles
  }
  // Cells of side range_m, unless that makes far more cells than points (one robot far away).
  const double max_cells = cells_per_point * static_cast<double>(points_.size()) + 64.0;
  double cell = range_m;
  while (cellsAlong(extent.x, cell) * cellsAlong(extent.y, cell) > max_cells) {
    cell *= 2.0;
  }
  cell_m_ = cell;
  origin_ = lo;
  columns_ = static_cast<std::size_t>(cellsAlong(extent.x, cell));
  rows_ = static_cast<std::size_t>(cellsAlong(extent.y, cell));
  fill();
}

void SpatialGrid::fill() {
  // Counting sort by cell; filling in index order keeps each cell ascending.
  const std::size_t cells = columns_ * rows_;
  cell_of_.assign(points_.size(), cells);  // `cells`: not placed (non-finite)
  cell_start_.assign(cells + 1, 0);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (isFinite(points_[i])) {
      cell_of_[i] = row(points_[i].y) * columns_ + column(points_[i].x);
      ++cell_start_[cell_of_[i] + 1];
    }
  }
  for (std::size_t c = 0; c < cells; ++c) {
    if (cell_start_[c + 1] > 0) {
      occupied_.push_back(c);  // (still counts here: cell c holds cell_start_[c + 1] points)
    }
    cell_start_[c + 1] += cell_start_[c];
  }
  items_.resize(cell_start_.back());
  // cell_start_[c] serves as cell c's write position, then is shifted back by one cell.
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (cell_of_[i] < cells) {
      items_[cell_start_[cell_of_[i]]++] = i;
    }
  }
  for (std::size_t c = cells; c > 0; --c) {
    cell_start_[c] = cell_start_[c - 1];
  }
  cell_start_[0] = 0;
}

std::size_t SpatialGrid::column(double x) const {
  return cellIndex(x, origin_.x, cell_m_, columns_);
}

std::size_t SpatialGrid::row(double y) const {
  return cellIndex(y, origin_.y, cell_m_, rows_);
}

void SpatialGrid::bruteForce(Vec2 p, std::vector<std::size_t>& out) const {
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (distance(p, points_[i]) <= range_m_) {
      out.push_back(i);
    }
  }
}

void SpatialGrid::query(Vec2 p, std::vector<std::size_t>& out) const {
  out.clear();
  if (columns_ == 0 || !isFinite(p)) {
    bruteForce(p, out);
    return;
  }
  // Widen the searched box by far more than the rounding of the coordinates and of distance(), so
  // a point that passes the exact test always lies in an examined cell (cell indices are monotone).
  const double wx = range_m_ + 1e-9 * (std::abs(p.x) + range_m_);
  const double wy = range_m_ + 1e-9 * (std::abs(p.y) + range_m_);
  const std::size_t c0 = column(p.x - wx);
  const std::size_t c1 = column(p.x + wx);
  const std::size_t r0 = row(p.y - wy);
  const std::size_t r1 = row(p.y + wy);
  const WithinRange within(range_m_);
  for (std::size_t r = r0; r <= r1; ++r) {
    for (std::size_t c = c0; c <= c1; ++c) {
      const std::size_t cell = r * columns_ + c;
      for (std::size_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
        if (within(p, points_[items_[k]])) {
          out.push_back(items_[k]);
        }
      }
    }
  }
  std::sort(out.begin(), out.end());
}

std::vector<std::size_t> SpatialGrid::query(Vec2 p) const {
  std::vector<std::size_t> out;
  query(p, out);
  return out;
}

namespace {

/// The pair of smallest squared distance among the grid's candidate pairs, and its distance when
/// that is within the grid's range; nullopt otherwise (then no pair is within the range).
std::optional<double> closestPairInGrid(const std::vector<Vec2>& points, const SpatialGrid& grid) {
  double best2 = std::numeric_limits<double>::infinity();
  std::size_t bi = 0;
  std::size_t bj = 0;
  grid.forEachCandidatePair([&](std::size_t i, std::size_t j) {
    const double d2 = squaredNorm(points[j] - points[i]);
    if (d2 < best2 || (d2 == best2 && std::make_pair(i, j) < std::make_pair(bi, bj))) {
      best2 = d2;
      bi = i;
      bj = j;
    }
  });
  if (!std::isfinite(best2) || !WithinRange(grid.range_m())(points[bi], points[bj])) {
    return std::nullopt;
  }
  return distance(points[bi], points[bj]);  // (exact ties between pairs within rounding aside, the smallest)
}

}  // namespace

double minimumPairDistance(const std::vector<Vec2>& points, SpatialGrid& grid, double start_range_m) {
  double best = std::numeric_limits<double>::infinity();
  if (points.size() < 2) {
    return best;
  }
  if (!(start_range_m > 0.0) || !std::isfinite(start_range_m)) {
    throw InvalidArgument("minimumPairDistance needs a finite start range > 0");
  }
  for (double range = start_range_m; range <= 1e6 && !std::isfinite(best); range *= 2.0) {
    grid.assign(points, range);
    if (const auto d = closestPairInGrid(points, grid)) {
      best = *d;
    }
  }
  return std::isfinite(best) ? best : minimumPairwiseDistance(points);  // points over a million metres apart
}

}  // namespace morepucks::sim
