// SPDX-License-Identifier: GPL-3.0-or-later
// One robot's share of the decentralised estimator of lambda_2 (thesis §4.2): the power iteration
// of Eq. 4.5 (with the k4 term) on the robot's component v of the Fiedler vector, and two PI
// average-consensus estimators (Eq. 4.2) of Ave(v) (z1, w1) and Ave(v^2) (z2, w2); the estimate is
// lambda_2^i = (k3 / k2) (1 - z2) (Eq. 4.4). Neighbours' states arrive one control step late through
// the message channel: each robot integrates its own state over the control period with the
// neighbours' last states held, in sub-steps independent of the control rate (the estimator is stiff).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

namespace morepucks::controllers::connectivity {

/// Gains of Eqs. 4.2 and 4.5. Proposition 4.1 (bounded state) needs k1 = gamma = k3; the estimate
/// needs k3 / k2 above every lambda_2 met (at equilibrium |v|^2 = N (1 - k2 lambda_2 / k3) > 0).
struct EstimatorGains {
  double k1 = 21.0;              ///< weight of Ave(v) (drives v orthogonal to 1)
  double k2 = 3.0;               ///< weight of the weighted Laplacian
  double k3 = 21.0;              ///< weight of the normalisation Ave(v^2) - 1
  double k4 = 0.1;               ///< the boundedness term -k4 |v| v (Eq. 4.5)
  double gamma = 21.0;           ///< input gain of the PI estimators
  double kp = 10.0;              ///< proportional consensus gain K_p
  double ki = 3.0;               ///< integral consensus gain K_i
  double max_substep_s = 0.001;  ///< longest RK4 sub-step
};

/// chi_i = [v, z1, w1, z2, w2]: what a robot integrates and broadcasts.
struct EstimatorState {
  double v = 0.0;
  double z1 = 0.0;
  double w1 = 0.0;
  double z2 = 0.0;
  double w2 = 0.0;
};

/// A neighbour's last broadcast state and the weight a_ij of the edge (Eq. 4.32).
struct NeighbourState {
  double weight = 0.0;
  EstimatorState state;
};

/// Number of values of a packed state.
inline constexpr std::size_t kEstimatorStateSize = 5;

std::vector<double> pack(const EstimatorState& s);
/// nullopt unless `data` holds exactly kEstimatorStateSize finite numbers.
std::optional<EstimatorState> unpack(const std::vector<double>& data);

class Lambda2Estimator {
 public:
  explicit Lambda2Estimator(const EstimatorGains& gains = {});

  /// Starts from v = v0 and all averages 0 (the estimate then starts at k3 / k2, far above any
  /// threshold, so that a connectivity term starts gently).
  void reset(double v0);
  /// Integrates the own state over dt_s with the neighbours' last states held (RK4 sub-steps). A
  /// robot broadcasts the state this leaves, so its neighbours hold the value of the start of their
  /// next period: the one-step latency of the channel becomes a zero-order hold, stable for the
  /// default gains at control periods up to 0.1 s (extrapolating with the neighbours' rates was
  /// tried and diverges).
  void advance(double dt_s, const std::vector<NeighbourState>& neighbours);

  const EstimatorState& state() const { return state_; }
  const EstimatorGains& gains() const { return gains_; }
  /// lambda_2^i of Eq. 4.4.
  double lambda2() const { return gains_.k3 / gains_.k2 * (1.0 - state_.z2); }
  /// The time derivative of the own state with the neighbours held (the right-hand side of
  /// Eqs. 4.2 and 4.5); exposed for tests.
  EstimatorState derivative(const EstimatorState& s, const std::vector<NeighbourState>& neighbours) const;

 private:
  EstimatorGains gains_;
  EstimatorState state_;
};

}  // namespace morepucks::controllers::connectivity
