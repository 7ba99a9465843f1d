// SPDX-License-Identifier: GPL-3.0-or-later
// The decentralised lambda_2 estimator of thesis §4.2 (Eqs. 4.2, 4.4, 4.5), one robot's share.
#include "connectivity/lambda2_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace morepucks::controllers::connectivity {
namespace {

EstimatorState axpy(const EstimatorState& x, double h, const EstimatorState& d) {
  return {x.v + h * d.v, x.z1 + h * d.z1, x.w1 + h * d.w1, x.z2 + h * d.z2, x.w2 + h * d.w2};
}

}  // namespace

std::vector<double> pack(const EstimatorState& s) {
  return {s.v, s.z1, s.w1, s.z2, s.w2};
}

std::optional<EstimatorState> unpack(const std::vector<double>& d) {
  if (d.size() != kEstimatorStateSize || !std::all_of(d.begin(), d.end(), [](double x) { return std::isfinite(x); })) {
    return std::nullopt;
  }
  return EstimatorState{d[0], d[1], d[2], d[3], d[4]};
}

Lambda2Estimator::Lambda2Estimator(const EstimatorGains& gains) : gains_(gains) {}

void Lambda2Estimator::reset(double v0) {
  state_ = EstimatorState{v0, 0.0, 0.0, 0.0, 0.0};
}

EstimatorState Lambda2Estimator::derivative(const EstimatorState& s, const std::vector<NeighbourState>& nb) const {
  const EstimatorGains& g = gains_;
  double lap_v = 0.0;                                             // sum_j a_ij (v_i - v_j): the weighted Laplacian
  double lap_z1 = 0.0, lap_w1 = 0.0, lap_z2 = 0.0, lap_w2 = 0.0;  // the unweighted one (L_*)
  for (const NeighbourState& n : nb) {
    const EstimatorState& j = n.state;
    lap_v += n.weight * (s.v - j.v);
    lap_z1 += s.z1 - j.z1;
    lap_w1 += s.w1 - j.w1;
    lap_z2 += s.z2 - j.z2;
    lap_w2 += s.w2 - j.w2;
  }
  EstimatorState d;
  d.v = -g.k1 * s.z1 - g.k2 * lap_v - g.k3 * (s.z2 - 1.0) * s.v - g.k4 * std::abs(s.v) * s.v;
  d.z1 = g.gamma * (s.v - s.z1) - g.kp * lap_z1 + g.ki * lap_w1;
  d.w1 = -g.ki * lap_z1;
  d.z2 = g.gamma * (s.v * s.v - s.z2) - g.kp * lap_z2 + g.ki * lap_w2;
  d.w2 = -g.ki * lap_z2;
  return d;
}

void Lambda2Estimator::advance(double dt_s, const std::vector<NeighbourState>& neighbours) {
  if (!(dt_s > 0.0)) {
    return;
  }
  const int steps = std::max(1, static_cast<int>(std::ceil(dt_s / gains_.max_substep_s - 1e-9)));
  const double h = dt_s / steps;
  EstimatorState x = state_;
  for (int k = 0; k < steps; ++k) {
    const EstimatorState d1 = derivative(x, neighbours);
    const EstimatorState d2 = derivative(axpy(x, 0.5 * h, d1), neighbours);
    const EstimatorState d3 = derivative(axpy(x, 0.5 * h, d2), neighbours);
    const EstimatorState d4 = derivative(axpy(x, h, d3), neighbours);
    x = {x.v + h / 6.0 * (d1.v + 2.0 * d2.v + 2.0 * d3.v + d4.v),
         x.z1 + h / 6.0 * (d1.z1 + 2.0 * d2.z1 + 2.0 * d3.z1 + d4.z1),
         x.w1 + h / 6.0 * (d1.w1 + 2.0 * d2.w1 + 2.0 * d3.w1 + d4.w1),
         x.z2 + h / 6.0 * (d1.z2 + 2.0 * d2.z2 + 2.0 * d3.z2 + d4.z2),
         x.w2 + h / 6.0 * (d1.w2 + 2.0 * d2.w2 + 2.0 * d3.w2 + d4.w2)};
  }
  state_ = x;
}

}  // namespace morepucks::controllers::connectivity
