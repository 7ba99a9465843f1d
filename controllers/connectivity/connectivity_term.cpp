// SPDX-License-Identifier: GPL-3.0-or-later
// The shared connectivity term of chapter 4 (estimator exchange, Eqs. 4.32, 4.41, 4.46, 4.67, 4.85).
#include "connectivity/connectivity_term.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "morepucks/control/graph.hpp"
#include "morepucks/model/error.hpp"

#include "connectivity/connectivity_math.hpp"

namespace morepucks::controllers::connectivity {

void TermConfig::fields(control::ParamFields& f, double default_gain, const std::string& gain_unit) {
  const EstimatorGains g;
  f.choice(maintenance, "maintenance", Maintenance::standard,
           {{"off", Maintenance::off}, {"standard", Maintenance::standard}, {"selective", Maintenance::selective}},
           "connectivity term: off, standard (Eq. 4.46) or selective (Eq. 4.67, Algorithm 3)");
  f.real(epsilon_tilde, "epsilon_tilde", 1.0, 0.0, 100.0, "", "eps~ of Eq. 4.46: the estimate's threshold");
  f.real(gain, "connectivity_gain", default_gain, 0.0, 1e6, gain_unit,
         "scales csch^2 x d(lambda2)/dp_i (the thesis: 1)");
  f.real(csch2_max, "csch2_max", 100.0, 1.0, 1e9, "", "cap of csch^2(lambda2^i - eps~), used at and below eps~");
  f.real(rho, "rho", 1e-5, 0.0, 1.0, "", "rho of Eq. 4.71: gamma_i of non-critical agents");
  f.real(delta, "delta", 0.8, 0.01, 0.99, "", "delta of Eq. 4.69: close neighbours within delta R");
  f.boolean(critical_below_threshold, "critical_below_threshold", true,
            "selective: true (the remedy): an estimate at or below eps~ makes the agent critical too; "
            "false: Algorithm 3 alone (the thesis)");
  f.choice(unit_eigenvector, "eigenvector", true, {{"unit", true}, {"raw", false}},
           "unit: (v_i - v_j)^2 / (N z2), the gradient of lambda2 itself; raw: the estimated v~ as it is "
           "(|v~|^2 = N (1 - k2 lambda2 / k3))");
  f.real(gains.k1, "k1", g.k1, 0.0, 1e4, "1/s", "k1 of Eq. 4.5 (Prop. 4.1: k1 = gamma = k3)");
  f.real(gains.k2, "k2", g.k2, 1e-6, 1e4, "1/s", "k2 of Eq. 4.5 (k3/k2 must exceed every lambda2 met)");
  f.real(gains.k3, "k3", g.k3, 0.0, 1e4, "1/s", "k3 of Eq. 4.5");
  f.real(gains.k4, "k4", g.k4, 0.0, 1e4, "1/s", "k4 of Eq. 4.5 (bounds the state; biases the estimate)");
  f.real(gains.gamma, "gamma", g.gamma, 0.0, 1e4, "1/s", "gamma of Eq. 4.2");
  f.real(gains.kp, "kp", g.kp, 0.0, 1e4, "1/s", "K_p of Eq. 4.2");
  f.real(gains.ki, "ki", g.ki, 0.0, 1e4, "1/s", "K_i of Eq. 4.2");
  f.real(gains.max_substep_s, "estimator_substep_s", g.max_substep_s, 1e-5, 0.1, "s",
         "longest RK4 sub-step of the estimator");
}

TermConfig TermConfig::limitedTo(double limit) const {
  TermConfig c = *this;
  c.term_limit = limit;
  return c;
}

std::vector<double> TermResult::abarAt(double lambda_floor) const {
  const double c =
      gain_gamma * robustCsch2(std::max(lambda2, lambda_floor) - epsilon_tilde, csch2_max) / (sigma_m * sigma_m);
  std::vector<double> a;
  for (const EdgeTerm& e : edges) {
    a.push_back(c * e.dv2 * e.weight);
  }
  return a;
}

ConnectivityTerm::ConnectivityTerm(const TermConfig& config) : config_(config), estimator_(config.gains) {}

void ConnectivityTerm::reset(const control::ResetContext& context) {
  std::seed_seq seq{static_cast<std::uint64_t>(context.seed), static_cast<std::uint64_t>(context.self.value)};
  std::mt19937_64 rng(seq);
  estimator_.reset(std::uniform_real_distribution<double>(-1.0, 1.0)(rng));
}

TermResult ConnectivityTerm::step(const control::ControlInput& in, control::ControlOutput& out) {
  if (!std::isfinite(in.sensing_range_m)) {
    throw Error("connectivity controllers need a finite channel.sensing_range_m (the weights of Eq. 4.32 need R)");
  }
  TermResult r;
  r.sigma_m = control::weightSigma(in.sensing_range_m, in.weight_threshold);
  r.lambda2 = estimator_.lambda2();
  r.csch2_max = config_.csch2_max;
  r.epsilon_tilde = config_.epsilon_tilde;
  // The newest state each neighbour sent.
  std::map<int, const control::Message*> latest;
  for (const auto& m : in.inbox) {
    if (m.topic == kEstimatorTopic) {
      auto& slot = latest[m.sender.value];
      if (slot == nullptr || m.sent_t_s >= slot->sent_t_s) {
        slot = &m;
      }
    }
  }
  const EstimatorState& own = estimator_.state();
  const Vec2 p = in.controlledPoint();
  const double n = static_cast<double>(std::max<std::size_t>(in.active.size(), in.neighbours.size() + 1));
  const double norm2 = config_.unit_eigenvector ? n * std::max(own.z2, 1e-3) : 1.0;
  const double s2 = r.sigma_m * r.sigma_m;
  std::vector<NeighbourState> states;
  std::vector<Vec2> positions;
  for (const auto& nb : in.neighbours) {
    EdgeTerm e;
    e.id = nb.id;
    e.position = in.controlledPoint(nb.pose);
    const double d = distance(p, e.position);
    e.weight = std::exp(-d * d / (2.0 * s2));
    positions.push_back(e.position);
    const auto it = latest.find(nb.id.value);
    if (it != latest.end()) {
      if (const auto s = unpack(it->second->data)) {
        states.push_back({e.weight, *s});
        e.dv2 = (own.v - s->v) * (own.v - s->v) / norm2;
      }
    }
    r.edges.push_back(e);
  }
  if (config_.maintenance == Maintenance::selective) {
    r.critical = isCritical(p, positions, in.sensing_range_m, config_.delta) ||
                 (config_.critical_below_threshold && r.lambda2 <= config_.epsilon_tilde);
  }
  const double gamma_i = config_.maintenance == Maintenance::off ? 0.0 : r.critical ? 1.0 : config_.rho;
  r.gain_gamma = config_.gain * gamma_i;
  r.coefficient = r.gain_gamma * robustCsch2(r.lambda2 - config_.epsilon_tilde, config_.csch2_max) / s2;
  for (EdgeTerm& e : r.edges) {
    e.abar = r.coefficient * e.dv2 * e.weight;
    r.uc -= (p - e.position) * e.abar;  // -abar_ij (p_i - p_j): Eq. 4.41 times the factor
  }
  const double m = norm(r.uc);
  if (m > config_.term_limit) {
    r.uc_scale = config_.term_limit / m;
    r.uc = r.uc * r.uc_scale;
  }
  estimator_.advance(in.dt_s, states);
  out.outbox.push_back({std::nullopt, kEstimatorTopic, pack(estimator_.state())});
  out.diagnostics.push_back({"lambda2_estimate", r.lambda2});
  out.diagnostics.push_back({"uc_norm", norm(r.uc)});
  out.diagnostics.push_back({"critical", r.critical ? 1.0 : 0.0});
  return r;
}

}  // namespace morepucks::controllers::connectivity
