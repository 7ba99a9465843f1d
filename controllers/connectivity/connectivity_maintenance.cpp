// SPDX-License-Identifier: GPL-3.0-or-later
// connectivity_maintenance: chapter 4's decentralised connectivity maintenance for single
// integrators (and e-pucks through their controlled point), p'_i = u_i^c + u_i^d (Eq. 4.52): the
// connectivity term of Eq. 4.46 (standard) or 4.67 (selective), combined with an external law u^d:
// none, the disconnecting law (Eq. 4.130), consensus rendezvous (Eq. 4.87) or consensus formation
// with the modified bias (Eqs. 4.90, 4.94-4.95) moving at a common velocity; plus a bounded
// repulsion from the arena's obstacles and an optional bounded short-range repulsion between robots.
// The formation law reports formation_error_m, its distance from p = p-bar + alpha 1.
#include <algorithm>
#include <cmath>
#include <vector>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

#include "connectivity/connectivity_math.hpp"
#include "connectivity/connectivity_term.hpp"
#include "consensus/formation_shapes.hpp"

namespace morepucks::controllers {

using connectivity::ConnectivityTerm;

class ConnectivityMaintenance final : public control::ControlFunction {
 public:
  explicit ConnectivityMaintenance(const control::ParamSet& p)
      : term_(connectivity::termConfig(p, p.real("max_speed_m_s"))),
        external_(p.text("external")),
        disconnecting_speed_(p.real("disconnecting_speed_m_s")),
        consensus_gain_(p.real("consensus_gain_1_s")),
        radius_(p.real("formation_radius_m")),
        phase_(p.real("formation_phase_rad")),
        formation_velocity_(p.realList("formation_velocity_m_s")),
        bias_k_(p.real("bias_k")),
        obstacle_influence_(p.real("obstacle_influence_m")),
        obstacle_speed_(p.real("obstacle_speed_m_s")),
        separation_(p.real("separation_m")),
        separation_speed_(p.real("separation_speed_m_s")),
        max_speed_(p.real("max_speed_m_s")) {}

  static control::ControllerInfo describe() {
    using control::ParamSpec;
    auto params = connectivity::termParams(0.02, "m^2/s");
    const std::vector<ParamSpec> own = {
        ParamSpec::text("external", "rendezvous", {"none", "disconnecting", "rendezvous", "formation"},
                        "the external law u^d: none, disconnecting (Eq. 4.130), rendezvous (Eq. 4.87), formation "
                        "(Eqs. 4.90, 4.95)"),
        ParamSpec::real("disconnecting_speed_m_s", 0.05, 0.0, 1.0, "m/s", "k of Eq. 4.130"),
        ParamSpec::real("consensus_gain_1_s", 0.2, 0.0, 50.0, "1/s",
                        "gain of the consensus term -L_* p of Eqs. 4.87 and 4.90 (the thesis: 1)"),
        ParamSpec::real("formation_radius_m", 0.25, 0.0, 2.0, "m",
                        "p-bar: a regular polygon (hexagon for 6) of this radius"),
        ParamSpec::real("formation_phase_rad", 0.0, -10.0, 10.0, "rad", "angle of the first robot's slot"),
        ParamSpec::realList("formation_velocity_m_s", {0.0, 0.0}, 2, 2, -1.0, 1.0, "m/s",
                            "common offset added to the formation law: the formation's velocity"),
        ParamSpec::real("bias_k", 2.0, 1.0, 100.0, "", "k > 1 of Eq. 4.95: below k eps~ the bias uses k eps~"),
        ParamSpec::real("obstacle_influence_m", 0.12, 0.0, 1.0, "m", "obstacles closer than this push back"),
        ParamSpec::real("obstacle_speed_m_s", 0.1, 0.0, 1.0, "m/s", "largest push of the obstacles (bounded)"),
        ParamSpec::real("separation_m", 0.0, 0.0, 1.0, "m",
                        "robots whose centres are closer than this push apart (not in the thesis; 0: off): keeps "
                        "bodies and camera markers apart at a rendezvous"),
        ParamSpec::real("separation_speed_m_s", 0.05, 0.0, 1.0, "m/s", "largest push between robots (bounded)"),
        ParamSpec::real("max_speed_m_s", 0.2, 0.0, 1.0, "m/s",
                        "cap of the connectivity term and of the whole command (direction kept)"),
    };
    params.insert(params.end(), own.begin(), own.end());
    return {
        "connectivity_maintenance",
        "connectivity",
        "Decentralised connectivity maintenance (lambda2 estimation, csch^2 gradient; standard or selective) with an "
        "external law: disconnecting, rendezvous or formation (thesis ch. 4).",
        params,
        control::ViewScope::neighbourhood,
        control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    term_.reset(ctx);
    const auto it = std::find(ctx.group.begin(), ctx.group.end(), ctx.self);
    rank_ = static_cast<std::size_t>(it - ctx.group.begin());
    group_ = ctx.group;
    slots_ = formationOffsets("ring", std::max<std::size_t>(ctx.group.size(), 1), radius_, 0.0, phase_, {});
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    control::ControlOutput out;
    const auto term = term_.step(in, out);
    Vec2 u = term.uc + external(in, term);
    if (in.arena != nullptr) {
      u += connectivity::obstacleRepulsion(*in.arena, in.controlledPoint(), obstacle_influence_, obstacle_speed_);
    }
    if (separation_ > 0.0) {
      std::vector<Vec2> others;
      for (const auto& nb : in.neighbours) {
        others.push_back(nb.pose.position());
      }
      u += connectivity::separationRepulsion(in.pose.position(), others, separation_, separation_speed_);
    }
    if (external_ == "formation") {
      out.diagnostics.push_back({"formation_error_m", formationError(in, term)});
    }
    const double s = norm(u);
    if (s > max_speed_) {
      u = u * (max_speed_ / s);
    }
    out.command = control::Command::velocity(u);
    return out;
  }

 private:
  Vec2 slotOf(RobotId id) const {
    const auto it = std::find(group_.begin(), group_.end(), id);
    return it == group_.end() ? Vec2{} : slots_[static_cast<std::size_t>(it - group_.begin())];
  }

  /// The largest |(p_i - pbar_i) - (p_j - pbar_j)| over the neighbours: 0 exactly when every
  /// neighbour sits at its slot shifted by the same alpha as this robot (p = pbar + alpha 1 on a
  /// connected graph).
  double formationError(const control::ControlInput& in, const connectivity::TermResult& term) const {
    const Vec2 offset = in.controlledPoint() - slotOf(in.self);
    double worst = 0.0;
    for (const auto& e : term.edges) {
      worst = std::max(worst, distance(offset, e.position - slotOf(e.id)));
    }
    return worst;
  }

  Vec2 external(const control::ControlInput& in, const connectivity::TermResult& term) const {
    const Vec2 p = in.controlledPoint();
    if (external_ == "disconnecting") {
      return connectivity::disconnectingVelocity(rank_ + 1, group_.size(), disconnecting_speed_);
    }
    if (external_ == "rendezvous") {
      Vec2 u;
      for (const auto& e : term.edges) {
        u -= (p - e.position) * consensus_gain_;
      }
      return u;
    }
    if (external_ == "formation") {
      // u^d = -L_* p + b with b_i = sum_j (1 + abar_ij(max(lambda2^i, k eps~))) (pbar_i - pbar_j).
      const std::vector<double> abar = term.abarAt(bias_k_ * term.epsilon_tilde);
      const Vec2 mine = slotOf(in.self);
      Vec2 u{formation_velocity_[0], formation_velocity_[1]};
      for (std::size_t j = 0; j < term.edges.size(); ++j) {
        const auto& e = term.edges[j];
        u -= (p - e.position) * consensus_gain_;
        u += (mine - slotOf(e.id)) * (consensus_gain_ + abar[j]);
      }
      return u;
    }
    return {};
  }

  ConnectivityTerm term_;
  std::string external_;
  double disconnecting_speed_;
  double consensus_gain_;
  double radius_;
  double phase_;
  std::vector<double> formation_velocity_;
  double bias_k_;
  double obstacle_influence_;
  double obstacle_speed_;
  double separation_;
  double separation_speed_;
  double max_speed_;
  std::size_t rank_ = 0;
  std::vector<RobotId> group_;
  std::vector<Vec2> slots_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConnectivityMaintenance);
