// SPDX-License-Identifier: GPL-3.0-or-later
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/control/graph.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::control {
namespace {

TEST(Graph, WeightedGraphFallsToTheThresholdAtTheRange) {
  const double r = 0.3;
  const double delta = 0.1;
  const double sigma = weightSigma(r, delta);
  EXPECT_NEAR(std::exp(-r * r / (2 * sigma * sigma)), delta, 1e-12);
  EXPECT_NEAR(sigma, 0.3 / std::sqrt(2.0 * std::log(10.0)), 1e-12);
  // Two robots: L = [[a, -a], [-a, a]], lambda_2 = 2a.
  for (double d : {0.05, 0.2, 0.3}) {
    const auto a = weightedAdjacency({{0, 0}, {d, 0}}, r, delta);
    EXPECT_NEAR(fiedler(laplacian(a)).lambda2, 2.0 * std::exp(-d * d / (2 * sigma * sigma)), 1e-12) << d;
  }
  EXPECT_NEAR(fiedler(laplacian(weightedAdjacency({{0, 0}, {r, 0}}, r, delta))).lambda2, 2.0 * delta, 1e-12);
  EXPECT_NEAR(fiedler(laplacian(weightedAdjacency({{0, 0}, {r + 1e-6, 0}}, r, delta))).lambda2, 0.0, 1e-12);
  // An equilateral triangle of side s: the complete graph K3 with weight w, lambda_2 = 3w.
  const Polygon tri = regularPolygon({1, 1}, 0.1, 3);
  const double side = distance(tri.vertices[0], tri.vertices[1]);
  const double w = std::exp(-side * side / (2 * sigma * sigma));
  EXPECT_NEAR(fiedler(laplacian(weightedAdjacency(tri.vertices, r, delta))).lambda2, 3.0 * w, 1e-9);
  EXPECT_THROW(weightSigma(0.0, 0.1), InvalidArgument);
  EXPECT_THROW(weightSigma(0.3, 1.0), InvalidArgument);
  EXPECT_THROW(weightedAdjacency({{0, 0}}, 0.3, 0.0), InvalidArgument);
}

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
