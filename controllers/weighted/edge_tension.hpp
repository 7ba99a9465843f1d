// SPDX-License-Identifier: GPL-3.0-or-later
// The edge-tension function of the weighted-graph formation law (thesis §3.4.1): the energy of one
// edge (Eq. 3.81), its weight (Eq. 3.86) and the constant K that puts its minimum at a desired
// distance (Eq. 3.83). Also used for the virtual edges to obstacles (Eq. 3.96).
#pragma once

namespace morepucks::controllers {

/// asinh(1) = (1/2) log(3 + 2 sqrt 2): where the weight of an edge vanishes, in units of K.
inline constexpr double kTensionZeroArgument = 0.88137358701954302523;

/// One edge: alpha (α_ij), the safety distance delta_m (δ) and K_m (K_ij).
struct EdgeTension {
  double alpha = 1.0;
  double delta_m = 0.0;
  double k_m = 1.0;
};

/// K_ij such that the energy is smallest at desired_m (Eq. 3.83 solved for K).
/// @throws InvalidArgument unless desired_m > delta_m >= 0.
double tensionConstant(double desired_m, double delta_m);
/// The edge of desired length desired_m (Eq. 3.83) with weight scale alpha.
EdgeTension edgeForDistance(double alpha, double desired_m, double delta_m);
/// Where the energy is smallest: D = δ + K asinh(1) (Eq. 3.83).
double desiredDistance(const EdgeTension& edge);
/// w_ij = α (1 − csch²((l − δ)/K)) (Eq. 3.86): negative (repulsive) below D, positive above.
/// Even in (l − δ): a length below δ (a discrete step overshooting) still repels.
double edgeWeight(const EdgeTension& edge, double length_m);
/// V_ij = α (coth((l − δ)/K) + l/K − V_min), zero at D (Eqs. 3.81-3.82); +inf for l <= δ.
double edgeEnergy(const EdgeTension& edge, double length_m);

}  // namespace morepucks::controllers
