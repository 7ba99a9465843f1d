// SPDX-License-Identifier: GPL-3.0-or-later
// Edge tension, weight and K of the weighted-graph formation law (thesis Eqs. 3.81-3.86).
#include "weighted/edge_tension.hpp"

#include <cmath>
#include <limits>

#include "morepucks/model/error.hpp"

namespace morepucks::controllers {

double tensionConstant(double desired_m, double delta_m) {
  if (!(delta_m >= 0.0) || !(desired_m > delta_m)) {
    throw InvalidArgument("edge tension: the desired distance must exceed the safety distance delta >= 0");
  }
  return (desired_m - delta_m) / kTensionZeroArgument;
}

EdgeTension edgeForDistance(double alpha, double desired_m, double delta_m) {
  return {alpha, delta_m, tensionConstant(desired_m, delta_m)};
}

double desiredDistance(const EdgeTension& edge) {
  return edge.delta_m + edge.k_m * kTensionZeroArgument;
}

double edgeWeight(const EdgeTension& edge, double length_m) {
  const double s = std::sinh((length_m - edge.delta_m) / edge.k_m);
  if (s == 0.0) {
    return -std::numeric_limits<double>::infinity();
  }
  return edge.alpha * (1.0 - 1.0 / (s * s));
}

double edgeEnergy(const EdgeTension& edge, double length_m) {
  const double z = (length_m - edge.delta_m) / edge.k_m;
  if (!(z > 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  // V_min: the value at z = asinh(1), where coth = sqrt 2 and l/K = δ/K + asinh(1).
  const double v_min = std::sqrt(2.0) + edge.delta_m / edge.k_m + kTensionZeroArgument;
  return edge.alpha * (1.0 / std::tanh(z) + length_m / edge.k_m - v_min);
}

}  // namespace morepucks::controllers
