// SPDX-License-Identifier: GPL-3.0-or-later
// apf_formation: the baseline of thesis Fig. 3.27, offset consensus (its ref. [69], thesis
// Eq. 4.90) plus repulsive artificial potentials between robots (its ref. [70]), on the controlled
// points:
//     u_i = -k sum_j ((x_i - x_j) - (p_i - p_j)) + k_r sum_{j: d_ij < d_0} (1/d_ij - 1/d_0) / d_ij² · (x_i - x_j)/d_ij
// the gradient of U_rep = (k_r/2)(1/d - 1/d_0)² (Khatib's FIRAS field). With d_0 below every desired
// distance the repulsion is silent in the formation, which is then the consensus equilibrium.
#include <algorithm>
#include <cmath>

#include "morepucks/control/registry.hpp"

#include "consensus/formation_shapes.hpp"
#include "weighted/own_history.hpp"

namespace morepucks::controllers {

class ApfFormation final : public control::ControlFunction {
 public:
  explicit ApfFormation(const control::ParamSet& p)
      : gain_(p.real("gain_1_s")),
        repulsion_(p.real("repulsion_gain_m4_s")),
        range_(p.real("repulsion_range_m")),
        max_speed_(p.real("max_speed_m_s")),
        shape_(p.text("shape")),
        radius_(p.real("radius_m")),
        spacing_(p.real("spacing_m")),
        phase_(p.real("phase_rad")),
        custom_(p.realList("offsets_m")),
        drift_{p.real("drift_x_m_s"), p.real("drift_y_m_s")},
        drift_start_(p.real("drift_start_s")),
        drift_end_(p.real("drift_end_s")),
        snapshot_(p.boolean("same_snapshot")),
        settled_from_(p.real("settled_from_s")) {}

  static control::ControllerInfo describe() {
    using control::ParamSpec;
    return {"apf_formation",
            "weighted",
            "Baseline of thesis Fig. 3.27: offset consensus (ref. [69], Eq. 4.90) plus repulsive potentials "
            "(ref. [70]): u_i = -k sum_j ((x_i-x_j)-(p_i-p_j)) + k_r sum_j (1/d-1/d0)/d^2 (x_i-x_j)/d for d < d0.",
            {ParamSpec::real("gain_1_s", 0.5, 0.0, 50.0, "1/s", "k: consensus gain"),
             ParamSpec::real("repulsion_gain_m4_s", 0.002, 0.0, 10.0, "m^4/s",
                             "k_r: repulsive potential gain, u = k_r l (1/d - 1/d_0) / d^3"),
             ParamSpec::real("repulsion_range_m", 0.3, 0.0, 5.0, "m", "d_0: range of the repulsive potential"),
             ParamSpec::real("max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)"),
             ParamSpec::text("shape", "ring", {"ring", "line", "grid", "custom"}, "desired shape"),
             ParamSpec::real("radius_m", 0.3, 0.0, 5.0, "m", "ring radius"),
             ParamSpec::real("spacing_m", 0.2, 0.0, 5.0, "m", "line/grid spacing"),
             ParamSpec::real("phase_rad", 0.0, -10.0, 10.0, "rad", "angle of the first ring position"),
             ParamSpec::realList("offsets_m", {}, 0, 2 * 1000, -10.0, 10.0, "m",
                                 "custom shape: x0, y0, x1, y1, ... by robot rank (robots sorted by id)"),
             ParamSpec::real("drift_x_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, x"),
             ParamSpec::real("drift_y_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, y"),
             ParamSpec::real("drift_start_s", 0.0, 0.0, 1e6, "s", "the common velocity applies from this time"),
             ParamSpec::real("drift_end_s", 1e6, 0.0, 1e6, "s", "... until this time"),
             ParamSpec::real("settled_from_s", 1e6, 0.0, 1e6, "s",
                             "from this time shape_error_m is also reported as shape_error_settled_m"),
             ParamSpec::boolean("same_snapshot", false,
                                "relative positions from one snapshot: own point as old as the neighbour's")},
            control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    group_ = ctx.group;
    places_ = formationOffsets(shape_, group_.size(), radius_, spacing_, phase_, custom_);
    history_.clear();
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 p = in.controlledPoint();
    history_.record(in.t_s, p, 30.0);
    const Vec2 mine = placeOf(in.self);
    Vec2 u{0.0, 0.0};
    double worst = 0.0, squares = 0.0;
    for (const auto& n : in.neighbours) {
      const Vec2 own = snapshot_ ? history_.at(in.t_s - n.age_s) : p;
      const Vec2 l = own - in.controlledPoint(n.pose);  // x_i - x_j
      const Vec2 wanted = mine - placeOf(n.id);
      u -= (l - wanted) * gain_;
      const double d = norm(l);
      if (d < range_ && d > 0.0) {
        u += l * (repulsion_ * (1.0 / d - 1.0 / range_) / (d * d * d));
      }
      const double e = d - norm(wanted);
      worst = std::max(worst, std::abs(e));
      squares += e * e;
    }
    if (in.t_s >= drift_start_ && in.t_s < drift_end_) u += drift_;
    const double speed = norm(u);
    if (speed > max_speed_) u = u * (max_speed_ / speed);
    control::ControlOutput out;
    out.command = control::Command::velocity(u);
    out.diagnostics.push_back({"shape_error_m", worst});
    if (in.t_s >= settled_from_) out.diagnostics.push_back({"shape_error_settled_m", worst});
    if (!in.neighbours.empty()) {
      out.diagnostics.push_back({"pair_distance_mse_m2", squares / static_cast<double>(in.neighbours.size())});
    }
    return out;
  }

 private:
  Vec2 placeOf(RobotId id) const {
    const auto it = std::lower_bound(group_.begin(), group_.end(), id);
    if (it == group_.end() || *it != id) return {};
    return places_[static_cast<std::size_t>(it - group_.begin())];
  }

  double gain_;
  double repulsion_;
  double range_;
  double max_speed_;
  std::string shape_;
  double radius_;
  double spacing_;
  double phase_;
  std::vector<double> custom_;
  Vec2 drift_;
  double drift_start_;
  double drift_end_;
  bool snapshot_;
  double settled_from_;
  std::vector<RobotId> group_;
  std::vector<Vec2> places_;
  OwnHistory history_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ApfFormation);
