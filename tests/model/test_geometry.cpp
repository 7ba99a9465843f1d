// SPDX-License-Identifier: GPL-3.0-or-later
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/arena.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks {
namespace {

TEST(Geometry, RotateAndFrames) {
  const Vec2 r = rotate({1.0, 0.0}, kPi / 2);
  EXPECT_NEAR(r.x, 0.0, 1e-12);
  EXPECT_NEAR(r.y, 1.0, 1e-12);
  const Pose2D pose{1.0, 2.0, kPi / 2};
  const Vec2 local = toLocal(pose, {1.0, 3.0});  // one metre ahead
  EXPECT_NEAR(local.x, 1.0, 1e-12);
  EXPECT_NEAR(local.y, 0.0, 1e-12);
  const Vec2 back = toWorld(pose, local);
  EXPECT_NEAR(back.x, 1.0, 1e-12);
  EXPECT_NEAR(back.y, 3.0, 1e-12);
}

TEST(Geometry, SegmentDistance) {
  EXPECT_DOUBLE_EQ(distanceToSegment({0.5, 1.0}, {0, 0}, {1, 0}), 1.0);
  EXPECT_DOUBLE_EQ(distanceToSegment({2.0, 0.0}, {0, 0}, {1, 0}), 1.0);
  EXPECT_DOUBLE_EQ(distanceToSegment({3.0, 4.0}, {0, 0}, {0, 0}), 5.0);
}

TEST(Geometry, PolygonAreaCentroidContains) {
  const Polygon square{{{0, 0}, {2, 0}, {2, 2}, {0, 2}}};
  EXPECT_DOUBLE_EQ(signedArea(square), 4.0);
  Polygon cw = square;
  std::reverse(cw.vertices.begin(), cw.vertices.end());
  EXPECT_DOUBLE_EQ(signedArea(cw), -4.0);
  const Vec2 c = centroid(square);
  EXPECT_NEAR(c.x, 1.0, 1e-12);
  EXPECT_NEAR(c.y, 1.0, 1e-12);
  EXPECT_TRUE(contains(square, {1, 1}));
  EXPECT_TRUE(contains(square, {2, 1}));  // boundary counts as inside
  EXPECT_FALSE(contains(square, {2.1, 1}));
  const Polygon l_shape{{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}};
  EXPECT_FALSE(contains(l_shape, {1.5, 1.5}));
  EXPECT_TRUE(contains(l_shape, {0.5, 1.5}));
  EXPECT_NEAR(distanceToBoundary(l_shape, {1.5, 1.5}), 0.5, 1e-12);
}

TEST(Geometry, RegularPolygonHasEqualSides) {
  const Polygon hex = regularPolygon({1, 1}, 0.5, 6);
  ASSERT_EQ(hex.vertices.size(), 6U);
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_NEAR(distance(hex.vertices[i], hex.vertices[(i + 1) % 6]), 0.5, 1e-12);
  }
  EXPECT_THROW(regularPolygon({0, 0}, 1.0, 2), InvalidArgument);
}

TEST(Geometry, SpreadAndPairwiseDistance) {
  const std::vector<Vec2> pts{{0, 0}, {2, 0}, {1, 3}};
  EXPECT_NEAR(centroid(pts).x, 1.0, 1e-12);
  EXPECT_NEAR(centroid(pts).y, 1.0, 1e-12);
  EXPECT_NEAR(spread(pts), 2.0, 1e-12);
  EXPECT_NEAR(minimumPairwiseDistance(pts), 2.0, 1e-12);
  EXPECT_TRUE(std::isinf(minimumPairwiseDistance({{1, 1}})));
}

TEST(Arena, InsideWallsAndObstacles) {
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.0, 0.75}, 0.1});
  arena.obstacles.push_back(PolygonObstacle{{{{0.2, 0.2}, {0.4, 0.2}, {0.4, 0.4}, {0.2, 0.4}}}});
  EXPECT_TRUE(arena.inside({0.1, 0.1}));
  EXPECT_FALSE(arena.inside({0.1, 0.1}, 0.2));
  EXPECT_FALSE(arena.inside({2.1, 0.5}));
  EXPECT_NEAR(arena.distanceToWalls({0.5, 0.3}), 0.3, 1e-12);
  EXPECT_NEAR(arena.distanceToObstacles({1.3, 0.75}), 0.2, 1e-12);
  EXPECT_NEAR(arena.distanceToObstacles({0.3, 0.3}), -0.1, 1e-12);
}

TEST(Arena, PushOutClearsObstaclesAndWalls) {
  Arena arena;
  arena.obstacles.push_back(CircleObstacle{{1.0, 0.75}, 0.1});
  const Vec2 q = arena.pushOut({1.05, 0.75}, 0.035);
  EXPECT_NEAR(distance(q, {1.0, 0.75}), 0.135, 1e-12);
  const Vec2 w = arena.pushOut({-0.5, 1.6}, 0.035);
  EXPECT_DOUBLE_EQ(w.x, 0.035);
  EXPECT_DOUBLE_EQ(w.y, 1.5 - 0.035);
  arena.obstacles.push_back(PolygonObstacle{{{{0.2, 0.2}, {0.4, 0.2}, {0.4, 0.4}, {0.2, 0.4}}}});
  const Vec2 inside = arena.pushOut({0.39, 0.3}, 0.035);
  EXPECT_NEAR(inside.x, 0.435, 1e-12);
  EXPECT_NEAR(inside.y, 0.3, 1e-12);
}

}  // namespace
TEST(Geometry, HalfSeparationPutsOverlappingDiscsJustApart) {
  const Vec2 a{1.0, 1.0};
  const Vec2 b{1.03, 1.04};  // 0.05 apart, 0.07 needed
  const Vec2 h = halfSeparation(a, b, 0.07);
  EXPECT_NEAR(distance(a - h, b + h), 0.07, 1e-12);
  EXPECT_NEAR(h.x / h.y, 0.03 / 0.04, 1e-12) << "along the line of centres";
  EXPECT_EQ(halfSeparation(a, {1.1, 1.0}, 0.07), (Vec2{0.0, 0.0})) << "apart already";
  const Vec2 same = halfSeparation(a, a, 0.07);
  EXPECT_NEAR(same.x, 0.035, 1e-12);
  EXPECT_EQ(same.y, 0.0);
}

}  // namespace morepucks
