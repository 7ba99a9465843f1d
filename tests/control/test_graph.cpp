// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/control/graph.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::control {
namespace {

TEST(Graph, CycleAndPathLambda2MatchClosedForms) {
  for (int n : {4, 5, 6, 8, 10}) {
    // cycle: points on a circle, range just over the side length
    const Polygon ring = regularPolygon({0, 0}, 1.0, n);
    const double side = distance(ring.vertices[0], ring.vertices[1]);
    const auto a = diskAdjacency(ring.vertices, side * 1.01);
    EXPECT_NEAR(fiedler(laplacian(a)).lambda2, 2.0 - 2.0 * std::cos(kTwoPi / n), 1e-9) << "cycle " << n;
    std::vector<Vec2> line;
    for (int k = 0; k < n; ++k) {
      line.push_back({0.1 * k, 0.0});
    }
    EXPECT_NEAR(fiedler(laplacian(diskAdjacency(line, 0.101))).lambda2, 2.0 - 2.0 * std::cos(kPi / n), 1e-9)
        << "path " << n;
  }
}

TEST(Graph, CompleteGraphAndComponents) {
  const std::vector<Vec2> pts{{0, 0}, {0.1, 0}, {0, 0.1}, {0.1, 0.1}};
  const auto a = diskAdjacency(pts, 1.0);
  EXPECT_NEAR(fiedler(laplacian(a)).lambda2, 4.0, 1e-9);
  EXPECT_EQ(connectedComponents(a), 1);
  const std::vector<Vec2> split{{0, 0}, {0.1, 0}, {5, 5}, {5.1, 5}};
  const auto b = diskAdjacency(split, 0.5);
  EXPECT_EQ(connectedComponents(b), 2);
  EXPECT_NEAR(fiedler(laplacian(b)).lambda2, 0.0, 1e-9);
}

TEST(Graph, FiedlerVectorIsUnitAndOrthogonalToOnes) {
  const std::vector<Vec2> pts{{0, 0}, {0.2, 0}, {0.4, 0}, {0.2, 0.2}, {0.6, 0.05}};
  const auto r = fiedler(laplacian(diskAdjacency(pts, 0.3)));
  EXPECT_NEAR(r.vector.norm(), 1.0, 1e-12);
  EXPECT_NEAR(r.vector.sum(), 0.0, 1e-9);
  EXPECT_GT(r.lambda2, 0.0);
}

}  // namespace
}  // namespace morepucks::control
