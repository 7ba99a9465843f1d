// SPDX-License-Identifier: GPL-3.0-or-later
// consensus_formation: offset consensus, thesis Eqs. (4.90)-(4.91) without the connectivity term:
//     u = -L p + b,  b = L p_bar   <=>   u_i = -k sum_{j in N_i} ((p_i - p_j) - (p_bar_i - p_bar_j)) + v_0
// p_bar holds the desired positions relative to the formation centre; the group converges to
// p = alpha 1 + p_bar (Eq. 4.92) while the graph stays connected. v_0 is an optional common
// velocity of the formation (thesis §4.5 simulations).
#include <algorithm>
#include <cmath>

#include "morepucks/control/registry.hpp"

#include "consensus/formation_shapes.hpp"

namespace morepucks::controllers {

class ConsensusFormation final : public control::ControlFunction {
 public:
  explicit ConsensusFormation(const control::ParamSet& p)
      : gain_(p.real("gain_1_s")),
        max_speed_(p.real("max_speed_m_s")),
        shape_(p.text("shape")),
        radius_(p.real("radius_m")),
        spacing_(p.real("spacing_m")),
        phase_(p.real("phase_rad")),
        custom_(p.realList("offsets_m")),
        drift_{p.real("drift_x_m_s"), p.real("drift_y_m_s")} {}

  static control::ControllerInfo describe() {
    using control::ParamSpec;
    return {"consensus_formation",
            "consensus",
            "Formation by offset consensus (thesis Eq. 4.90-4.91): u_i = -k sum_j ((p_i-p_j) - (pbar_i-pbar_j)).",
            {ParamSpec::real("gain_1_s", 0.5, 0.0, 50.0, "1/s", "consensus gain k"),
             ParamSpec::real("max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)"),
             ParamSpec::text("shape", "ring", {"ring", "line", "grid", "custom"}, "desired shape"),
             ParamSpec::real("radius_m", 0.3, 0.0, 5.0, "m", "ring radius"),
             ParamSpec::real("spacing_m", 0.2, 0.0, 5.0, "m", "line/grid spacing"),
             ParamSpec::real("phase_rad", 0.0, -10.0, 10.0, "rad", "angle of the first ring position"),
             ParamSpec::realList("offsets_m", {}, 0, 2 * 1000, -10.0, 10.0, "m",
                                 "custom shape: x0, y0, x1, y1, ... by robot rank (robots sorted by id)"),
             ParamSpec::real("drift_x_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, x"),
             ParamSpec::real("drift_y_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, y")},
            control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    group_ = ctx.group;
    offsets_ = formationOffsets(shape_, group_.size(), radius_, spacing_, phase_, custom_);
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 p = in.controlledPoint();
    const Vec2 pbar_i = offsetOf(in.self);
    Vec2 u = drift_;
    double error = 0.0;
    Vec2 target{0.0, 0.0};  // where the errors to every neighbour would vanish (their mean)
    for (const auto& n : in.neighbours) {
      const Vec2 pj = in.controlledPoint(n.pose);
      const Vec2 e = (p - pj) - (pbar_i - offsetOf(n.id));
      u -= e * gain_;
      error += norm(e);
      target += pj + pbar_i - offsetOf(n.id);
    }
    const double speed = norm(u);
    if (speed > max_speed_) {
      u = u * (max_speed_ / speed);
    }
    control::ControlOutput out;
    out.command = control::Command::velocity(u);
    out.diagnostics.push_back({"formation_error_m", in.neighbours.empty() ? 0.0 : error / in.neighbours.size()});
    if (!in.neighbours.empty()) {  // the live view draws it: the robot's place in the formation
      const double n = static_cast<double>(in.neighbours.size());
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

  double gain_;
  double max_speed_;
  std::string shape_;
  double radius_;
  double spacing_;
  double phase_;
  std::vector<double> custom_;
  Vec2 drift_;
  std::vector<RobotId> group_;
  std::vector<Vec2> offsets_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ConsensusFormation);
