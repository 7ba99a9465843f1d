// SPDX-License-Identifier: GPL-3.0-or-later
// The sparse group graph against the dense reference (control::weightedAdjacency, a dense
// eigen-solver, components by a breadth-first search here): lambda_2 of the whole graph and of
// each component, on random groups of up to 200 robots, connected and not, cold and warm-started.
#include <algorithm>
#include <cmath>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "morepucks/control/graph.hpp"
#include "morepucks/sim/group_graph.hpp"

namespace morepucks::sim {
namespace {

constexpr double kRange = 0.3;

ChannelConfig channel() {
  ChannelConfig c;
  c.sensing_range_m = kRange;
  c.weight_threshold = 0.1;
  return c;
}

std::vector<Vec2> randomGroup(std::size_t n, double side_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, side_m);
  std::vector<Vec2> p(n);
  for (auto& q : p) {
    q = {u(rng), u(rng)};
  }
  return p;
}

/// The components of a dense adjacency, each as its robots ascending, ordered by their first.
std::vector<std::vector<std::size_t>> componentsOf(const Eigen::MatrixXd& a) {
  const auto n = static_cast<std::size_t>(a.rows());
  std::vector<int> seen(n, 0);
  std::vector<std::vector<std::size_t>> out;
  for (std::size_t s = 0; s < n; ++s) {
    if (seen[s]) continue;
    std::vector<std::size_t> c;
    std::queue<std::size_t> q;
    q.push(s);
    seen[s] = 1;
    while (!q.empty()) {
      const std::size_t i = q.front();
      q.pop();
      c.push_back(i);
      for (std::size_t j = 0; j < n; ++j) {
        if (!seen[j] && a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) > 0.0) {
          seen[j] = 1;
          q.push(j);
        }
      }
    }
    std::sort(c.begin(), c.end());
    out.push_back(c);
  }
  return out;
}

double denseLambda2(const std::vector<Vec2>& p) {
  return control::fiedler(control::laplacian(control::weightedAdjacency(p, kRange, 0.1))).lambda2;
}

void expectAgrees(double sparse, double dense, const std::string& what) {
  EXPECT_NEAR(sparse, dense, 1e-9 + 1e-7 * std::abs(dense)) << what;
}

/// Every component's and the whole graph's lambda_2 from `g` against the dense reference.
void checkAgainstDense(const GroupGraph& g, const std::vector<Vec2>& p, const std::string& what) {
  const Eigen::MatrixXd a = control::weightedAdjacency(p, kRange, 0.1);
  const auto components = componentsOf(a);
  ASSERT_EQ(g.components, static_cast<int>(components.size())) << what;
  ASSERT_TRUE(g.lambda2_true.has_value()) << what;
  if (components.size() == 1) {
    expectAgrees(*g.lambda2_true, denseLambda2(p), what + ", connected");
    EXPECT_TRUE(g.parts.empty());
    return;
  }
  EXPECT_EQ(*g.lambda2_true, 0.0) << what << ": disconnected";
  std::size_t k = 0;
  for (const auto& c : components) {
    if (c.size() < 2) continue;
    ASSERT_LT(k, g.parts.size()) << what;
    EXPECT_EQ(g.parts[k].first, c.front()) << what;
    EXPECT_EQ(g.parts[k].size, c.size()) << what;
    std::vector<Vec2> sub;
    for (const std::size_t i : c) sub.push_back(p[i]);
    expectAgrees(g.parts[k].lambda2, denseLambda2(sub), what + ", component of " + std::to_string(c.size()));
    ++k;
  }
  EXPECT_EQ(k, g.parts.size()) << what;
}

TEST(GroupGraph, SparseAgreesWithTheDenseReferenceUpTo200Robots) {
  int connected = 0;
  int disconnected = 0;
  for (const std::size_t n : {3U, 8U, 25U, 60U, 120U, 200U}) {
    for (const double per_robot_m2 : {0.012, 0.03, 0.12}) {  // about 20, 8 and 2 neighbours within the range
      for (unsigned seed = 1; seed <= 3; ++seed) {
        const auto p = randomGroup(n, std::sqrt(per_robot_m2 * static_cast<double>(n)), seed);
        GroupGraphSolver sparse_only(0);  // the sparse solver for every component of 3 or more
        const GroupGraph g = sparse_only.update(p, channel());
        const std::string what = std::to_string(n) + " robots, seed " + std::to_string(seed);
        checkAgainstDense(g, p, what);
        checkAgainstDense(GroupGraphSolver().update(p, channel()), p, what + " (default split)");
        (g.components == 1 ? connected : disconnected) += 1;
      }
    }
  }
  EXPECT_GT(connected, 5) << "both kinds of group were tried";
  EXPECT_GT(disconnected, 5);
}

TEST(GroupGraph, WarmStartedTicksGiveTheColdValues) {
  // 150 robots drifting for 20 ticks: the solver that starts each tick from the last Fiedler
  // vector agrees with a cold start and with the dense reference.
  auto p = randomGroup(150, std::sqrt(0.012 * 150.0), 7);
  std::mt19937 rng(3);
  std::normal_distribution<double> step(0.0, 0.004);
  GroupGraphSolver warm(0);
  for (int tick = 0; tick < 20; ++tick) {
    for (auto& q : p) {
      q.x += step(rng);
      q.y += step(rng);
    }
    const GroupGraph g = warm.update(p, channel());
    GroupGraphSolver cold(0);
    const GroupGraph c = cold.update(p, channel());
    ASSERT_EQ(g.components, c.components);
    expectAgrees(*g.lambda2_true, *c.lambda2_true, "tick " + std::to_string(tick));
    if (tick % 5 == 0) {
      checkAgainstDense(g, p, "tick " + std::to_string(tick));
    }
  }
}

TEST(GroupGraph, CoincidentRobotsAndEmptyGroups) {
  EXPECT_EQ(groupGraph({}, channel()).components, 0);
  // Two robots on the same spot are neighbours with weight 1 (as the dense adjacency has it).
  const std::vector<Vec2> p{{1.0, 1.0}, {1.0, 1.0}, {1.1, 1.0}};
  checkAgainstDense(GroupGraphSolver(0).update(p, channel()), p, "coincident");
}

}  // namespace
}  // namespace morepucks::sim
