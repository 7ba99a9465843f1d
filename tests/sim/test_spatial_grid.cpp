// SPDX-License-Identifier: GPL-3.0-or-later
// SpatialGrid against testing every point: random sets, the border cells, points exactly at the
// range, points outside the box, non-finite input and unlimited ranges.
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "morepucks/sim/spatial_grid.hpp"

namespace morepucks::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The oracle: every point tested.
std::vector<std::size_t> within(const std::vector<Vec2>& points, Vec2 p, double range_m) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (distance(p, points[i]) <= range_m) {
      out.push_back(i);
    }
  }
  return out;
}

void expectSameAsBruteForce(const std::vector<Vec2>& points, double range_m, const std::vector<Vec2>& queries) {
  const SpatialGrid grid(points, range_m);
  for (const Vec2& q : queries) {
    EXPECT_EQ(grid.query(q), within(points, q, range_m)) << "query (" << q.x << ", " << q.y << "), range " << range_m;
  }
}

TEST(SpatialGrid, RandomSetsGiveTheBruteForceAnswerInIndexOrder) {
  std::mt19937_64 rng(7);
  std::size_t nonempty = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t n = 1 + rng() % 400;
    const double w = std::uniform_real_distribution<double>(0.5, 20.0)(rng);
    const double range = std::uniform_real_distribution<double>(0.01, 2.0)(rng);
    std::uniform_real_distribution<double> ux(0.0, w);
    std::uniform_real_distribution<double> uy(0.0, 0.75 * w);
    std::vector<Vec2> points;
    for (std::size_t i = 0; i < n; ++i) {
      points.push_back({ux(rng), uy(rng)});
      if (i > 0 && rng() % 10 == 0) {
        points.push_back(points[i - 1]);  // coincident robots
      }
    }
    std::vector<Vec2> queries(points.begin(), points.begin() + std::min<std::size_t>(points.size(), 60));
    std::uniform_real_distribution<double> around(-2.0, w + 2.0);  // also beyond the box
    for (int k = 0; k < 60; ++k) {
      queries.push_back({around(rng), around(rng)});
    }
    const SpatialGrid grid(points, range);
    for (const Vec2& q : queries) {
      const auto expected = within(points, q, range);
      nonempty += expected.size() > 1 ? 1 : 0;
      ASSERT_EQ(grid.query(q), expected) << "trial " << trial;
    }
  }
  EXPECT_GT(nonempty, 500U) << "the random sets must actually have neighbours";
}

// Every pair within the range is a candidate exactly once (brute force the oracle), with the
// rows in any slicing, with coarse cells (an outlier far away) and with fine ones (a large cell
// budget), and with the non-finite points left out.
TEST(SpatialGrid, CandidatePairsHoldEveryPairWithinTheRangeOnce) {
  std::mt19937_64 rng(11);
  std::size_t close_pairs = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const std::size_t n = 2 + rng() % 300;
    const double w = std::uniform_real_distribution<double>(0.5, 20.0)(rng);
    const double range = std::uniform_real_distribution<double>(0.01, 1.0)(rng);
    std::uniform_real_distribution<double> u(0.0, w);
    std::vector<Vec2> points;
    for (std::size_t i = 0; i < n; ++i) {
      points.push_back({u(rng), 0.75 * u(rng)});
    }
    if (trial % 3 == 0) {
      points.push_back({1e5, -3e4});  // coarsens the cells
    }
    if (trial % 4 == 0) {
      points.push_back({std::numeric_limits<double>::quiet_NaN(), 1.0});
    }
    std::set<std::pair<std::size_t, std::size_t>> expected;
    for (std::size_t i = 0; i < points.size(); ++i) {
      for (std::size_t j = i + 1; j < points.size(); ++j) {
        if (distance(points[i], points[j]) <= range) {
          expected.insert({i, j});
        }
      }
    }
    close_pairs += expected.size();
    for (const double budget : {16.0, 256.0}) {
      SpatialGrid grid;
      grid.assign(points, range, budget);
      const std::size_t cut = grid.rows() / 3;
      std::map<std::pair<std::size_t, std::size_t>, int> seen;
      const auto visit = [&](std::size_t i, std::size_t j) {
        ASSERT_LT(i, j);
        ++seen[{i, j}];
      };
      grid.forEachCandidatePair(visit, 0, cut);  // two slices of rows
      grid.forEachCandidatePair(visit, cut, grid.rows());
      for (const auto& [pair, count] : seen) {
        ASSERT_EQ(count, 1) << "pair " << pair.first << "," << pair.second << " visited twice";
        ASSERT_TRUE(isFinite(points[pair.first]) && isFinite(points[pair.second]));
      }
      for (const auto& pair : expected) {
        ASSERT_EQ(seen.count(pair), 1U) << "trial " << trial << ": pair within the range never visited";
      }
      const WithinRange test(range);
      for (const auto& [pair, count] : seen) {
        EXPECT_EQ(test(points[pair.first], points[pair.second]), expected.count(pair) == 1);
      }
    }
  }
  EXPECT_GT(close_pairs, 300U) << "the random sets must have close pairs";
}

TEST(SpatialGrid, CellsAreTheRangeAndTheBorderCellsHoldTheBoxEdges) {
  // Points on every edge and corner of [0, 2] x [0, 1.5]; 0.5 m cells: 5 columns (x = 2 starts a
  // fifth one), 4 rows.
  std::vector<Vec2> points;
  for (double x = 0.0; x <= 2.0; x += 0.25) {
    points.push_back({x, 0.0});
    points.push_back({x, 1.5});
  }
  for (double y = 0.25; y < 1.5; y += 0.25) {
    points.push_back({0.0, y});
    points.push_back({2.0, y});
  }
  const SpatialGrid grid(points, 0.5);
  EXPECT_EQ(grid.cell_m(), 0.5);
  EXPECT_EQ(grid.columns(), 5U);
  EXPECT_EQ(grid.rows(), 4U);
  // The far corner sees exactly its two edge neighbours at 0.25 and 0.5 m and itself.
  std::vector<Vec2> found;
  for (std::size_t i : grid.query({2.0, 1.5})) {
    found.push_back(points[i]);
  }
  EXPECT_EQ(found.size(), 5U);
  expectSameAsBruteForce(points, 0.5,
                         {{2.0, 1.5}, {0.0, 0.0}, {2.0, 0.0}, {0.0, 1.5}, {1.0, 0.75}, {1.99, 1.49}, {0.01, 0.01}});
}

TEST(SpatialGrid, PointsExactlyAtTheRangeAreIn) {
  // 0.25 and the coordinates are exact in binary: distances are exactly 0.25 along both axes.
  const Vec2 c{1.0, 1.0};
  const std::vector<Vec2> points{c, {1.25, 1.0}, {0.75, 1.0}, {1.0, 1.25}, {1.0, 0.75}, {1.25, 1.25}, {1.5, 1.0}};
  const SpatialGrid grid(points, 0.25);
  EXPECT_EQ(grid.query(c), (std::vector<std::size_t>{0, 1, 2, 3, 4})) << "the diagonal at 0.354 m and 0.5 m are out";
  // A query centred on a cell boundary (x = 0.75 + 0.25 = 1.0 is one) reaches both sides.
  EXPECT_EQ(grid.query({0.75, 1.0}), (std::vector<std::size_t>{0, 2}));
  // Ranges that are not exact binary fractions: whatever the rounding says, the grid agrees.
  std::vector<Vec2> line;
  for (int k = 0; k <= 40; ++k) {
    line.push_back({0.1 * k, 0.3 * (k % 3)});
  }
  for (double r : {0.1, 0.3, 0.7, 1.0 / 3.0}) {
    expectSameAsBruteForce(line, r, line);
  }
}

TEST(SpatialGrid, APointFarOutsideTheArenaIsStillFound) {
  std::vector<Vec2> points{{0.5, 0.5}, {1.5, 1.0}, {-30.0, 400.0}, {-30.2, 400.1}, {1.9, 1.4}};
  const SpatialGrid grid(points, 0.3);
  // Far fewer cells than the 0.3 m ones the box would need (1400 x 1300).
  EXPECT_LE(grid.columns() * grid.rows(), 16U * points.size() + 64U);
  EXPECT_GE(grid.cell_m(), 0.3);
  EXPECT_EQ(grid.query({-30.0, 400.0}), (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(grid.query({1.7, 1.2}), (std::vector<std::size_t>{1, 4}));
  // Queries from outside the points' box (the border cells clamp them).
  EXPECT_EQ(grid.query({2.1, 1.5}), (std::vector<std::size_t>{4}));
  EXPECT_EQ(grid.query({0.3, 0.3}), (std::vector<std::size_t>{0}));
  EXPECT_TRUE(grid.query({100.0, -100.0}).empty());
  expectSameAsBruteForce(points, 0.3, {{-31.0, 399.0}, {-30.1, 400.05}, {2.2, 1.6}, {-1.0, -1.0}, {0.0, 1e6}});
}

TEST(SpatialGrid, UnlimitedZeroAndNegativeRanges) {
  const std::vector<Vec2> points{{0.0, 0.0}, {5.0, 1.0}, {1e6, -1e6}, {0.0, 0.0}, {kInf, 0.0}};
  EXPECT_EQ(SpatialGrid(points, kInf).query({1.0, 1.0}), (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(SpatialGrid(points, 0.0).query({0.0, 0.0}), (std::vector<std::size_t>{0, 3})) << "coincident only";
  EXPECT_TRUE(SpatialGrid(points, -1.0).query({0.0, 0.0}).empty());
  EXPECT_EQ(SpatialGrid(points, 1e300).query({0.0, 0.0}), (std::vector<std::size_t>{0, 1, 2, 3}))
      << "not the infinite point";
}

TEST(SpatialGrid, NonFinitePointsAndQueries) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Vec2> points{{0.0, 0.0}, {nan, 0.0}, {0.1, 0.0}, {kInf, -kInf}, {0.0, nan}};
  const SpatialGrid grid(points, 0.5);
  EXPECT_EQ(grid.query({0.0, 0.0}), (std::vector<std::size_t>{0, 2}));
  EXPECT_TRUE(grid.query({nan, 0.0}).empty());
  EXPECT_TRUE(grid.query({kInf, 0.0}).empty());
  EXPECT_TRUE(SpatialGrid(std::vector<Vec2>{Vec2{nan, nan}}, 0.5).query({0.0, 0.0}).empty());
  EXPECT_TRUE(SpatialGrid(std::vector<Vec2>{}, 0.5).query({0.0, 0.0}).empty());
  expectSameAsBruteForce(points, 0.5, {{0.05, 0.0}, {-kInf, 0.0}, {nan, nan}, {1e308, 1e308}});
  expectSameAsBruteForce(points, kInf, {{0.05, 0.0}, {-kInf, 0.0}, {nan, nan}});
}

TEST(SpatialGrid, ReusedOutputVectorIsCleared) {
  const SpatialGrid grid(std::vector<Vec2>{{0.0, 0.0}, {1.0, 0.0}}, 0.5);
  std::vector<std::size_t> out{42, 43};
  grid.query({1.0, 0.0}, out);
  EXPECT_EQ(out, (std::vector<std::size_t>{1}));
}

TEST(SpatialGrid, ReassignedGridForgetsTheOldPoints) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<Vec2> many;
  for (int i = 0; i < 300; ++i) {
    many.push_back({u(rng), u(rng)});
  }
  const std::vector<Vec2> few{{1.0, 1.0}, {1.2, 1.0}, {9.0, 9.0}};
  SpatialGrid grid(many, 0.4);
  grid.assign(few, 0.3);
  EXPECT_EQ(grid.size(), 3U);
  EXPECT_EQ(grid.query({1.1, 1.0}), (std::vector<std::size_t>{0, 1}));
  grid.assign(many, kInf);
  EXPECT_EQ(grid.query({5.0, 5.0}).size(), 300U);
  grid.assign(few, 0.1);
  EXPECT_EQ(grid.query({1.0, 1.0}), (std::vector<std::size_t>{0}));
  grid.assign(many, 0.7);
  for (int k = 0; k < 50; ++k) {
    const Vec2 q{u(rng), u(rng)};
    EXPECT_EQ(grid.query(q), within(many, q, 0.7));
  }
}

}  // namespace
}  // namespace morepucks::sim
