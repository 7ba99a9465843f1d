// SPDX-License-Identifier: GPL-3.0-or-later
// consensus_rendezvous: the linear consensus protocol  u_i = -k * sum_{j in N_i} (p_i - p_j)
// over the neighbours within sensing range (thesis ch. 4, Eq. 4.88 without the connectivity term).
// The group meets at the average of the starting positions as long as the graph stays connected.
// Positions are those of the controlled points (the point ahead of the axle on an e-puck).
#include <cmath>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::controllers {

class ConsensusRendezvous final : public control::ControlFunction {
 public:
  explicit ConsensusRendezvous(const control::ParamSet& p)
      : gain_(p.real("gain_1_s")),
        max_speed_(p.real("max_speed_m_s")),
        dead_band_(p.real("dead_band_m_s")),
        separation_(p.real("separation_m")),
        separation_gain_(p.real("separation_gain_1_s")) {}

  static control::ControllerInfo describe() {
    using control::ParamSpec;
    return {"consensus_rendezvous",
            "consensus",
            "Rendezvous by linear consensus: u_i = -k sum_j (p_i - p_j) over neighbours in range.",
            {ParamSpec::real("gain_1_s", 0.5, 0.0, 50.0, "1/s", "consensus gain k"),
             ParamSpec::real("max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)"),
             ParamSpec::real("dead_band_m_s", 0.0, 0.0, 0.1, "m/s", "commands slower than this become zero"),
             ParamSpec::real("separation_m", 0.0, 0.0, 1.0, "m",
                             "0: the pure law; > 0: neighbours closer than this push back (bodies stay apart)"),
             ParamSpec::real("separation_gain_1_s", 20.0, 0.0, 1000.0, "1/s", "strength of that push")},
            control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    Vec2 u;
    const Vec2 p = in.controlledPoint();
    for (const auto& n : in.neighbours) {
      const Vec2 q = in.controlledPoint(n.pose);
      u -= (p - q) * gain_;
      const double d = distance(p, q);
      if (separation_ > 0.0 && d < separation_) {
        const Vec2 away = d > 1e-9 ? (p - q) / d : Vec2{1.0, 0.0};
        u += away * (separation_gain_ * (separation_ - d));
      }
    }
    const double speed = norm(u);
    if (speed > max_speed_) {
      u = u * (max_speed_ / speed);
    }
    if (norm(u) < dead_band_) {
      u = {};
    }
    control::ControlOutput out;
    out.command = control::Command::velocity(u);
    out.diagnostics.push_back({"neighbours", static_cast<double>(in.neighbours.size())});
    return out;
  }

 private:
  double gain_;
  double max_speed_;
  double dead_band_;
  double separation_;
  double separation_gain_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConsensusRendezvous);
