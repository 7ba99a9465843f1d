// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/graph.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>

#include "morepucks/model/error.hpp"

namespace morepucks::control {

namespace {
/// Symmetric adjacency with a_ij = weight(d) for pairs within range_m (d = their distance).
template <class Weight>
Eigen::MatrixXd rangeAdjacency(const std::vector<Vec2>& positions, double range_m, Weight weight) {
  const auto n = static_cast<Eigen::Index>(positions.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const double d = distance(positions[static_cast<std::size_t>(i)], positions[static_cast<std::size_t>(j)]);
      if (d <= range_m) {
        a(i, j) = a(j, i) = weight(d);
      }
    }
  }
  return a;
}
}  // namespace

Eigen::MatrixXd diskAdjacency(const std::vector<Vec2>& positions, double range_m) {
  return rangeAdjacency(positions, range_m, [](double) { return 1.0; });
}

double weightSigma(double range_m, double weight_threshold) {
  MOREPUCKS_THROW_UNLESS(range_m > 0.0 && std::isfinite(range_m), "the sensing range must be positive");
  MOREPUCKS_THROW_UNLESS(weight_threshold > 0.0 && weight_threshold < 1.0, "the weight threshold must lie in (0, 1)");
  return range_m / std::sqrt(-2.0 * std::log(weight_threshold));
}

Eigen::MatrixXd weightedAdjacency(const std::vector<Vec2>& positions, double range_m, double weight_threshold) {
  const double sigma = weightSigma(range_m, weight_threshold);
  return rangeAdjacency(positions, range_m, [sigma](double d) { return std::exp(-d * d / (2.0 * sigma * sigma)); });
}

Eigen::MatrixXd laplacian(const Eigen::MatrixXd& adjacency) {
  MOREPUCKS_THROW_UNLESS(adjacency.rows() == adjacency.cols(), "adjacency matrix must be square");
  Eigen::MatrixXd l = -adjacency;
  l.diagonal().setZero();
  for (Eigen::Index i = 0; i < l.rows(); ++i) {
    l(i, i) = -l.row(i).sum();
  }
  return l;
}

FiedlerResult fiedler(const Eigen::MatrixXd& laplacian) {
  MOREPUCKS_THROW_UNLESS(laplacian.rows() >= 2 && laplacian.rows() == laplacian.cols(),
                         "lambda_2 needs a square Laplacian of at least 2 nodes");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(laplacian);
  MOREPUCKS_THROW_UNLESS(solver.info() == Eigen::Success, "eigen-decomposition failed");
  const Eigen::VectorXd& values = solver.eigenvalues();
  std::vector<Eigen::Index> order(static_cast<std::size_t>(values.size()));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return values(a) < values(b); });
  FiedlerResult r;
  r.lambda2 = values(order[1]);
  r.vector = solver.eigenvectors().col(order[1]).normalized();
  for (Eigen::Index i = 0; i < r.vector.size(); ++i) {
    if (std::abs(r.vector(i)) > 1e-12) {
      if (r.vector(i) < 0) {
        r.vector = -r.vector;
      }
      break;
    }
  }
  return r;
}

int connectedComponents(const Eigen::MatrixXd& adjacency) {
  const auto n = adjacency.rows();
  std::vector<int> label(static_cast<std::size_t>(n), -1);
  int components = 0;
  for (Eigen::Index s = 0; s < n; ++s) {
    if (label[static_cast<std::size_t>(s)] >= 0) {
      continue;
    }
    std::vector<Eigen::Index> stack{s};
    label[static_cast<std::size_t>(s)] = components;
    while (!stack.empty()) {
      const Eigen::Index i = stack.back();
      stack.pop_back();
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j != i && adjacency(i, j) != 0.0 && label[static_cast<std::size_t>(j)] < 0) {
          label[static_cast<std::size_t>(j)] = components;
          stack.push_back(j);
        }
      }
    }
    ++components;
  }
  return components;
}

}  // namespace morepucks::control
