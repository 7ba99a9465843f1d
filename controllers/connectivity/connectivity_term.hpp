// SPDX-License-Identifier: GPL-3.0-or-later
// The connectivity-maintenance term every law of chapter 4 shares: it runs the robot's share of the
// lambda_2 estimator (messages in and out), builds the weights of Eq. 4.32 from what the robot sees,
// and computes u_i^c = gamma_i csch^2(lambda_2^i - eps~) d(lambda~_2)/dp_i (Eqs. 4.41, 4.46, 4.67)
// with its edge coefficients a-bar_ij (Eq. 4.85), for the standard or the selective action.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "morepucks/control/controller.hpp"
#include "morepucks/control/param_fields.hpp"

#include "connectivity/lambda2_estimator.hpp"

namespace morepucks::controllers::connectivity {

/// Message topic of the estimator state.
inline constexpr std::uint32_t kEstimatorTopic = 0x4c32;  // "L2"

enum class Maintenance { off, standard, selective };

struct TermConfig {
  Maintenance maintenance = Maintenance::standard;
  double epsilon_tilde = 1.0;  ///< eps~ of Eq. 4.46
  double gain = 0.02;          ///< scales d(lambda)/dp (1/m) to the command (m^2/s, or N m for forces)
  double csch2_max = 100.0;    ///< cap of csch^2, reached at and below eps~
  double rho = 1e-5;           ///< gamma_i of non-critical agents (Eq. 4.71)
  double delta = 0.8;          ///< close/far split at delta R (Eq. 4.69)
  /// Selective action: an agent whose estimate is at or below eps~ acts as critical (the remedy; false:
  /// Algorithm 3 alone, the thesis's law).
  bool critical_below_threshold = true;
  bool unit_eigenvector = true;  ///< divide (v_i - v_j)^2 by the estimated |v|^2 = N z2 (else the raw v~)
  double term_limit = 0.2;       ///< |u_c| is capped here (m/s or N): bounded steps near eps~
  EstimatorGains gains;

  /// The parameters every connectivity law declares for the term and the estimator, bound to these
  /// members (all but term_limit, which the law sets from its own cap); connectivity_gain defaults to
  /// `default_gain` in `gain_unit`.
  void fields(control::ParamFields& f, double default_gain, const std::string& gain_unit);
  /// This configuration with |u_c| capped at `limit`.
  TermConfig limitedTo(double limit) const;
};

/// One neighbour as the term used it this step.
struct EdgeTerm {
  RobotId id;
  Vec2 position;        ///< the neighbour's controlled point
  double weight = 0.0;  ///< a_ij
  double abar = 0.0;    ///< a-bar_ij of Eq. 4.85 (with the gain), 0 without the neighbour's state
  double dv2 = 0.0;     ///< (v_i - v_j)^2 / |v|^2 (or raw)
};

struct TermResult {
  Vec2 uc;                   ///< the connectivity term, capped at term_limit
  double uc_scale = 1.0;     ///< the cap's factor on it (1 when not capped): what a bias cancelling it must use
  double lambda2 = 0.0;      ///< lambda_2^i before this step's update
  bool critical = true;      ///< Algorithm 3 (always true for the standard action)
  double coefficient = 0.0;  ///< gain gamma_i csch^2(lambda_2^i - eps~) / sigma^2
  double sigma_m = 0.0;
  std::vector<EdgeTerm> edges;
  /// a-bar_ij recomputed with lambda_2^i replaced by max(lambda_2^i, floor) (Eq. 4.95's bias).
  std::vector<double> abarAt(double lambda_floor) const;
  double csch2_max = 100.0;
  double epsilon_tilde = 1.0;
  double gain_gamma = 0.0;  ///< gain * gamma_i
};

class ConnectivityTerm {
 public:
  explicit ConnectivityTerm(const TermConfig& config);

  /// Draws v~(0) in [-1, 1] from the seed and the robot id; averages start at 0.
  void reset(const control::ResetContext& context);
  /// Reads the neighbours' states from the inbox, computes the term from the states of this step,
  /// advances the estimator by in.dt_s and appends the new state to `out` (broadcast) together with
  /// the diagnostics lambda2_estimate, uc_norm and critical.
  /// @throws Error when the sensing range is not finite (the weights need R).
  TermResult step(const control::ControlInput& in, control::ControlOutput& out);

  const Lambda2Estimator& estimator() const { return estimator_; }
  const TermConfig& config() const { return config_; }

 private:
  TermConfig config_;
  Lambda2Estimator estimator_;
};

}  // namespace morepucks::controllers::connectivity
