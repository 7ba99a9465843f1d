// SPDX-License-Identifier: GPL-3.0-or-later
// consensus_formation: offset consensus, thesis Eqs. (4.90)-(4.91) without the connectivity term:
//     u = -L p + b,  b = L p_bar   <=>   u_i = -k sum_{j in N_i} ((p_i - p_j) - (p_bar_i - p_bar_j)) + v_0
// p_bar holds the desired positions relative to the formation centre; the group converges to
// p = alpha 1 + p_bar (Eq. 4.92) while the graph stays connected. v_0 is an optional common
// velocity of the formation (thesis §4.5 simulations); with orbit_period_s it turns at a constant
// rate, so the formation's centre goes round a circle of radius |v_0| T / (2 pi) instead of a line.
#include <algorithm>
#include <cmath>
#include <utility>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/geometry.hpp"

#include "consensus/formation_shapes.hpp"

namespace morepucks::controllers {

class ConsensusFormation final : public control::ControlFunction {
 public:
  struct Params {
    double gain_1_s;
    double max_speed_m_s;
    FormationShapeParams shape;
    FormationDriftParams drift;
    double orbit_period_s;
    void fields(control::ParamFields& f) {
      f.real(gain_1_s, "gain_1_s", 0.5, 0.0, 50.0, "1/s", "consensus gain k");
      f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)");
      shape.fields(f);
      drift.velocityFields(f);
      f.real(orbit_period_s, "orbit_period_s", 0.0, 0.0, 1e6, "s",
             "the common velocity turns counter-clockwise once in this time (0: it keeps its direction)");
    }
  };

  explicit ConsensusFormation(Params p) : p_(std::move(p)) {}

  static control::ControllerDescription describe() {
    return {"consensus_formation", "consensus",
            "Formation by offset consensus (thesis Eq. 4.90-4.91): u_i = -k sum_j ((p_i-p_j) - (pbar_i-pbar_j)).",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    group_ = ctx.group;
    offsets_ = p_.shape.places(group_.size());
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 p = in.controlledPoint();
    const Vec2 pbar_i = offsetOf(in.self);
    Vec2 u = p_.drift.velocity_m_s;
    if (p_.orbit_period_s > 0.0) {
      u = rotate(u, 2.0 * 3.14159265358979323846 * in.t_s / p_.orbit_period_s);
    }
    double error = 0.0;
    Vec2 target{0.0, 0.0};  // where the errors to every neighbour would vanish (their mean)
    for (const auto& n : in.neighbours) {
      const Vec2 pj = in.controlledPoint(n.pose);
      const Vec2 e = (p - pj) - (pbar_i - offsetOf(n.id));
      u -= e * p_.gain_1_s;
      error += norm(e);
      target += pj + pbar_i - offsetOf(n.id);
    }
    const double speed = norm(u);
    if (speed > p_.max_speed_m_s) {
      u = u * (p_.max_speed_m_s / speed);
    }
    control::ControlOutput out;
    out.command = control::Command::velocity(u);
    out.diagnostics.push_back({"formation_error_m", in.neighbours.empty() ? 0.0 : error / in.neighbours.size()});
    if (!in.neighbours.empty()) {  // the live view draws it: the robot's place in the formation
      const auto n = static_cast<double>(in.neighbours.size());
      out.diagnostics.push_back({"target_x_m", target.x / n});
      out.diagnostics.push_back({"target_y_m", target.y / n});
    }
    return out;
  }

 private:
  Vec2 offsetOf(RobotId id) const {
    const auto it = std::lower_bound(group_.begin(), group_.end(), id);
    if (it == group_.end() || *it != id) {
      return {};  // a robot outside the declared group has no slot; treat its offset as the centre
    }
    return offsets_[static_cast<std::size_t>(it - group_.begin())];
  }

  Params p_;
  std::vector<RobotId> group_;
  std::vector<Vec2> offsets_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConsensusFormation);
