// SPDX-License-Identifier: GPL-3.0-or-later
// The group's sensing graph, sparse (see group_graph.hpp).
#include "morepucks/sim/group_graph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Spectra/SymEigsShiftSolver.h>

#include "morepucks/control/graph.hpp"

namespace morepucks::sim {

namespace {

std::size_t findRoot(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving
    i = parent[i];
  }
  return i;
}

/// (L - sigma I)^-1 for Spectra's shift-invert mode, by a sparse Cholesky factorisation (L - sigma I
/// is positive definite for a Laplacian L and sigma < 0): a symmetric factorisation, about half
/// the work of the general sparse LU that Spectra's own SparseSymShiftSolve uses.
class LaplacianShiftSolve {
 public:
  using Scalar = double;
  explicit LaplacianShiftSolve(const Eigen::SparseMatrix<double>& lower) : lower_(lower) {}
  Eigen::Index rows() const { return lower_.rows(); }
  Eigen::Index cols() const { return lower_.cols(); }
  void set_shift(double sigma) {
    Eigen::SparseMatrix<double> shifted = lower_;
    for (Eigen::Index i = 0; i < shifted.rows(); ++i) {
      shifted.coeffRef(i, i) -= sigma;
    }
    ldlt_.compute(shifted);
    if (ldlt_.info() != Eigen::Success) {
      throw std::invalid_argument("the shifted Laplacian is not positive definite");
    }
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<Eigen::VectorXd>(y_out, rows()) = ldlt_.solve(Eigen::Map<const Eigen::VectorXd>(x_in, rows()));
  }

 private:
  const Eigen::SparseMatrix<double>& lower_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt_;
};

/// Every component of two robots or more through `solve`, on the pool's threads when there is more
/// than one component worth sharing: the components go to one bucket per thread, the costliest first
/// to the least loaded bucket (a dense solve costs about m^3, a sparse one about 30 per edge).
template <class EdgeLists, class Solve>
void solveComponents(const std::vector<std::vector<std::size_t>>& members, const EdgeLists& edges, WorkerPool* pool,
                     std::size_t dense_up_to, const Solve& solve) {
  std::vector<std::pair<double, std::size_t>> costs;  // (cost, component)
  for (std::size_t c = 0; c < members.size(); ++c) {
    const auto m = static_cast<double>(members[c].size());
    if (members[c].size() >= 3) {
      costs.emplace_back(members[c].size() <= dense_up_to ? m * m * m : 30.0 * static_cast<double>(edges[c].size()), c);
    } else if (members[c].size() == 2) {
      solve(c);  // (closed form)
    }
  }
  const std::size_t threads = pool == nullptr ? 1 : pool->threads();
  if (threads < 2 || costs.size() < 2) {
    for (const auto& [cost, c] : costs) {
      solve(c);
    }
    return;
  }
  std::sort(costs.begin(), costs.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::vector<std::size_t>> buckets(threads);
  std::vector<double> load(threads, 0.0);
  for (const auto& [cost, c] : costs) {
    const auto least = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    buckets[least].push_back(c);
    load[least] += cost;
  }
  pool->forEach(
      threads,
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t b = begin; b < end; ++b) {
          for (const std::size_t c : buckets[b]) {
            solve(c);
          }
        }
      },
      1);
}

}  // namespace

GroupGraph GroupGraphSolver::update(const std::vector<Vec2>& positions, const ChannelConfig& channel,
                                    WorkerPool* pool) {
  GroupGraph g;
  const std::size_t n = positions.size();
  if (n == 0) {
    g.components = 0;
    return g;
  }
  const double r = channel.sensing_range_m;
  if (!std::isfinite(r)) {
    return g;  // everyone perceives everyone: one component, no weight law
  }
  // Every weight within the range is at least the threshold (> 0): the weighted graph has the disk
  // graph's edges, so one edge list serves both.
  const double sigma = control::weightSigma(r, channel.weight_threshold);
  grid_.assign(positions, r);
  edges_.clear();
  parent_.resize(n);
  std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  const WithinRange within(r);
  grid_.forEachCandidatePair([&](std::size_t i, std::size_t j) {
    if (within(positions[i], positions[j])) {
      edges_.push_back({i, j, std::exp(-squaredNorm(positions[j] - positions[i]) / (2.0 * sigma * sigma))});
      parent_[findRoot(parent_, j)] = findRoot(parent_, i);
    }
  });
  // Components by their smallest robot, each robot's index within its component.
  std::vector<std::vector<std::size_t>> members;
  std::vector<std::size_t> component_of_root(n, n);
  std::vector<std::size_t> component(n);
  local_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t root = findRoot(parent_, i);
    if (component_of_root[root] == n) {
      component_of_root[root] = members.size();
      members.emplace_back();
    }
    component[i] = component_of_root[root];
    local_[i] = members[component[i]].size();
    members[component[i]].push_back(i);
  }
  g.components = static_cast<int>(members.size());
  if (n < 2) {
    return g;
  }
  std::vector<std::vector<Edge>> edges(members.size());
  for (const Edge& e : edges_) {
    edges[component[e.i]].push_back({local_[e.i], local_[e.j], e.w});
  }
  if (fiedler_.size() != static_cast<Eigen::Index>(n)) {
    fiedler_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));  // nothing to start from
  }
  std::vector<double> lambda2(members.size(), 0.0);
  const auto solve = [&](std::size_t c) { lambda2[c] = componentLambda2(members[c], edges[c]); };
  solveComponents(members, edges, pool, dense_up_to_, solve);
  for (std::size_t c = 0; c < members.size(); ++c) {
    if (members[c].size() >= 2) {
      g.parts.push_back({members[c].front(), members[c].size(), lambda2[c]});
    }
  }
  g.lambda2_true = g.components == 1 ? g.parts.front().lambda2 : 0.0;
  if (g.components == 1) {
    g.parts.clear();
  }
  return g;
}

double GroupGraphSolver::componentLambda2(const std::vector<std::size_t>& members, const std::vector<Edge>& edges) {
  const auto m = static_cast<Eigen::Index>(members.size());
  if (members.size() == 2) {
    return 2.0 * edges.front().w;  // L = w [1 -1; -1 1]: eigenvalues 0 and 2w
  }
  if (members.size() <= dense_up_to_) {  // (and Lanczos needs 3 for two eigenpairs)
    Eigen::MatrixXd l = Eigen::MatrixXd::Zero(m, m);
    for (const Edge& e : edges) {
      const auto i = static_cast<Eigen::Index>(e.i);
      const auto j = static_cast<Eigen::Index>(e.j);
      l(i, j) -= e.w;
      l(j, i) -= e.w;
      l(i, i) += e.w;
      l(j, j) += e.w;
    }
    // The eigenvalues alone (ascending): the Fiedler vector of a small component is not needed.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> dense(l, Eigen::EigenvaluesOnly);
    return dense.eigenvalues()(1);
  }
  std::vector<Eigen::Triplet<double>> entries;  // the lower triangle (e.i < e.j: row j, column i)
  entries.reserve(edges.size() + members.size());
  Eigen::VectorXd degree = Eigen::VectorXd::Zero(m);
  for (const Edge& e : edges) {
    const auto i = static_cast<Eigen::Index>(e.i);
    const auto j = static_cast<Eigen::Index>(e.j);
    entries.emplace_back(j, i, -e.w);
    degree(i) += e.w;
    degree(j) += e.w;
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    entries.emplace_back(i, i, degree(i));
  }
  Eigen::SparseMatrix<double> l(m, m);
  l.setFromTriplets(entries.begin(), entries.end());
  // The two eigenvalues nearest a shift just below 0 (L - shift I is positive definite): 0 with the
  // constant vector, and lambda_2 with the Fiedler vector.
  const double shift = -1e-6 * (1.0 + degree.maxCoeff());
  if (const auto lambda2 = sparseLambda2(l, members, shift)) {
    return *lambda2;
  }
  // Not seen in practice (Lanczos on a positive definite operator): the dense solver where it is
  // affordable, else no value (NaN: logged, and kept out of the aggregates).
  for (const std::size_t i : members) {
    fiedler_(static_cast<Eigen::Index>(i)) = 0.0;
  }
  if (m > 2000) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const Eigen::MatrixXd lower = Eigen::MatrixXd(l);
  const Eigen::MatrixXd full = lower.selfadjointView<Eigen::Lower>();
  return control::fiedler(full).lambda2;
}

std::optional<double> GroupGraphSolver::sparseLambda2(const Eigen::SparseMatrix<double>& lower,
                                                      const std::vector<std::size_t>& members, double shift) {
  const auto m = lower.rows();
  try {
    LaplacianShiftSolve op(lower);
    Spectra::SymEigsShiftSolver<LaplacianShiftSolve> solver(op, 2, std::min<Eigen::Index>(m, 20), shift);
    Eigen::VectorXd start(m);
    double previous = 0.0;
    for (Eigen::Index k = 0; k < m; ++k) {
      start(k) = fiedler_(static_cast<Eigen::Index>(members[static_cast<std::size_t>(k)]));
      previous += start(k) * start(k);
    }
    if (previous > 0.0) {
      start.array() += 1.0 / std::sqrt(static_cast<double>(m));  // the constant vector's share too
      solver.init(start.data());
    } else {
      solver.init();
    }
    solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-11, Spectra::SortRule::LargestAlge);
    if (solver.info() != Spectra::CompInfo::Successful) {
      return std::nullopt;
    }
    const Eigen::VectorXd values = solver.eigenvalues();  // largest first: lambda_2, then about 0
    const Eigen::MatrixXd vectors = solver.eigenvectors();
    for (Eigen::Index k = 0; k < m; ++k) {
      fiedler_(static_cast<Eigen::Index>(members[static_cast<std::size_t>(k)])) = vectors(k, 0);
    }
    return values(0);
  } catch (const std::invalid_argument&) {  // the factorisation failed
    return std::nullopt;
  }
}

GroupGraph groupGraph(const std::vector<Vec2>& positions, const ChannelConfig& channel) {
  return GroupGraphSolver().update(positions, channel);
}

}  // namespace morepucks::sim
