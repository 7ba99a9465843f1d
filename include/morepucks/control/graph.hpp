// SPDX-License-Identifier: GPL-3.0-or-later
// Graph-theory helpers (thesis appendix A): adjacency of the communication graph, Laplacian,
// algebraic connectivity lambda_2 and the Fiedler vector.
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "morepucks/model/types.hpp"

namespace morepucks::control {

/// Unweighted disk graph: a_ij = 1 when 0 < |p_i - p_j| <= range_m.
Eigen::MatrixXd diskAdjacency(const std::vector<Vec2>& positions, double range_m);
/// Chapter 4's weighted sensing graph: a_ij = exp(-|p_i - p_j|^2 / (2 sigma^2)) for
/// 0 < |p_i - p_j| <= range_m and 0 beyond, with sigma chosen so that the weight has fallen to
/// weight_threshold (Delta) at the range: exp(-R^2 / (2 sigma^2)) = Delta.
/// @throws InvalidArgument for range_m <= 0 or a threshold outside (0, 1)
Eigen::MatrixXd weightedAdjacency(const std::vector<Vec2>& positions, double range_m, double weight_threshold);
/// The sigma of that weight law: R / sqrt(-2 ln Delta). @throws InvalidArgument as above
double weightSigma(double range_m, double weight_threshold);
/// Laplacian L = D - A of a symmetric weighted adjacency. @throws InvalidArgument if A is not square
Eigen::MatrixXd laplacian(const Eigen::MatrixXd& adjacency);

struct FiedlerResult {
  double lambda2 = 0.0;    ///< second-smallest Laplacian eigenvalue
  Eigen::VectorXd vector;  ///< unit-norm eigenvector of lambda2 (sign: first non-zero entry > 0)
};

/// Eigen-decomposition of a symmetric Laplacian with the eigenvalues explicitly sorted (Eigen
/// leaves them unsorted under -ffinite-math-only). @throws InvalidArgument for fewer than 2 nodes
FiedlerResult fiedler(const Eigen::MatrixXd& laplacian);
/// Number of connected components of the graph of a (weighted) adjacency matrix.
int connectedComponents(const Eigen::MatrixXd& adjacency);

}  // namespace morepucks::control
