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
  struct Params {
    double gain_1_s;
    double max_speed_m_s;
    double dead_band_m_s;
    double separation_m;
    double separation_gain_1_s;
    void fields(control::ParamFields& f) {
      f.real(gain_1_s, "gain_1_s", 0.5, 0.0, 50.0, "1/s", "consensus gain k");
      f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)");
      f.real(dead_band_m_s, "dead_band_m_s", 0.0, 0.0, 0.1, "m/s", "commands slower than this become zero");
      f.real(separation_m, "separation_m", 0.0, 0.0, 1.0, "m",
             "0: the pure law; > 0: neighbours whose body centre is closer than this push back");
      f.real(separation_gain_1_s, "separation_gain_1_s", 20.0, 0.0, 1000.0, "1/s", "strength of that push");
    }
  };

  explicit ConsensusRendezvous(const Params& p) : p_(p) {}

  static control::ControllerDescription describe() {
    return {"consensus_rendezvous", "consensus",
            "Rendezvous by linear consensus: u_i = -k sum_j (p_i - p_j) over neighbours in range.",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    Vec2 u;
    const Vec2 p = in.controlledPoint();
    for (const auto& n : in.neighbours) {
      u -= (p - in.controlledPoint(n.pose)) * p_.gain_1_s;
      u += separationPush(in.pose.position(), n.pose.position());
    }
    const double speed = norm(u);
    if (speed > p_.max_speed_m_s) {
      u = u * (p_.max_speed_m_s / speed);
    }
    if (norm(u) < p_.dead_band_m_s) {
      u = {};
    }
    control::ControlOutput out;
    out.command = control::Command::velocity(u);
    out.diagnostics.push_back({"neighbours", static_cast<double>(in.neighbours.size())});
    return out;
  }

 private:
  /// The push away from a neighbour whose body is closer than `separation_m`, measured between the
  /// bodies' centres: measured between the controlled points (each `lookahead_m` ahead of its body),
  /// two robots facing apart kept their points 0.14 m apart with their bodies 0.08 m apart, markers
  /// touching (the tracker then loses one of them).
  Vec2 separationPush(Vec2 self_m, Vec2 other_m) const {
    const double d = distance(self_m, other_m);
    if (p_.separation_m <= 0.0 || d >= p_.separation_m) {
      return {};
    }
    const Vec2 away = d > 1e-9 ? (self_m - other_m) / d : Vec2{1.0, 0.0};
    return away * (p_.separation_gain_1_s * (p_.separation_m - d));
  }

  Params p_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConsensusRendezvous);
