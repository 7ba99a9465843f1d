// SPDX-License-Identifier: GPL-3.0-or-later
// The group's sensing graph at one control tick, near-linear in the number of robots at a given
// density: neighbour pairs from a spatial grid, components by union-find, and lambda_2 of chapter
// 4's weighted graph on each connected component (a dense eigen-solver for small components,
// Spectra's sparse shift-invert Lanczos solver for large ones, warm-started from the previous
// tick's Fiedler vector).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "morepucks/model/types.hpp"
#include "morepucks/sim/channel.hpp"
#include "morepucks/sim/spatial_grid.hpp"
#include "morepucks/sim/worker_pool.hpp"

namespace morepucks::sim {

/// lambda_2 of one connected component of two robots or more.
struct ComponentLambda2 {
  std::size_t first = 0;  ///< the smallest index of its robots in the positions given
  std::size_t size = 0;   ///< how many robots
  double lambda2 = 0.0;
};

/// The group's graph at one control tick.
struct GroupGraph {
  /// lambda_2 of the weighted sensing graph (control::weightedAdjacency): 0 when it is disconnected;
  /// nullopt with fewer than 2 robots or an unlimited sensing range (the weight law needs a range).
  std::optional<double> lambda2_true;
  int components = 1;  ///< of the disk graph within the sensing range (0 without robots)
  /// With more than one component: each component's own lambda_2, by `first`.
  std::vector<ComponentLambda2> parts;
};

/// Computes GroupGraph tick after tick, keeping its scratch storage and the last Fiedler vector.
class GroupGraphSolver {
 public:
  /// Components of at most `dense_up_to` robots are solved densely (faster there); 0: never.
  explicit GroupGraphSolver(std::size_t dense_up_to = 80) : dense_up_to_(dense_up_to) {}
  /// The graph of `positions`; with a pool, the components are solved on its threads (the same
  /// values: each component is solved alone, whichever thread takes it).
  GroupGraph update(const std::vector<Vec2>& positions, const ChannelConfig& channel, WorkerPool* pool = nullptr);

 private:
  struct Edge {
    std::size_t i;
    std::size_t j;
    double w;
  };
  /// lambda_2 of one component's Laplacian; `members` ascending, `edges` between them. Touches
  /// only its members' entries of fiedler_: components may be solved at once on several threads.
  double componentLambda2(const std::vector<std::size_t>& members, const std::vector<Edge>& edges);
  /// By Spectra's shift-invert Lanczos on the Laplacian's lower triangle, warm-started from the
  /// last Fiedler vector (which it updates); nullopt when it does not converge.
  std::optional<double> sparseLambda2(const Eigen::SparseMatrix<double>& lower, const std::vector<std::size_t>& members,
                                      double shift);

  std::size_t dense_up_to_;
  SpatialGrid grid_;
  std::vector<Edge> edges_;
  std::vector<std::size_t> parent_;  ///< union-find
  std::vector<std::size_t> local_;   ///< a robot's index within its component
  Eigen::VectorXd fiedler_;          ///< the last tick's, by robot index (a warm start only)
};

/// One tick's graph without a history (a cold start): the same values.
GroupGraph groupGraph(const std::vector<Vec2>& positions, const ChannelConfig& channel);

}  // namespace morepucks::sim
