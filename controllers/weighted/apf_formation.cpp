// SPDX-License-Identifier: GPL-3.0-or-later
// apf_formation: the baseline of thesis Fig. 3.27, offset consensus (its ref. [69], thesis
// Eq. 4.90) plus repulsive artificial potentials between robots (its ref. [70]), on the controlled
// points:
//     u_i = -k sum_j ((x_i - x_j) - (p_i - p_j)) + k_r sum_{j: d_ij < d_0} (1/d_ij - 1/d_0) / d_ij² · (x_i - x_j)/d_ij
// the gradient of U_rep = (k_r/2)(1/d - 1/d_0)² (Khatib's FIRAS field). With d_0 below every desired
// distance the repulsion is silent in the formation, which is then the consensus equilibrium.
#include <algorithm>
#include <cmath>
#include <utility>

#include "morepucks/control/registry.hpp"

#include "consensus/formation_shapes.hpp"
#include "weighted/own_history.hpp"

namespace morepucks::controllers {

class ApfFormation final : public control::ControlFunction {
 public:
  struct Params {
    double gain_1_s;
    double repulsion_gain_m4_s;
    double repulsion_range_m;
    double max_speed_m_s;
    FormationShapeParams shape;
    FormationDriftParams drift;
    double settled_from_s;
    bool same_snapshot;
    void fields(control::ParamFields& f) {
      f.real(gain_1_s, "gain_1_s", 0.5, 0.0, 50.0, "1/s", "k: consensus gain");
      f.real(repulsion_gain_m4_s, "repulsion_gain_m4_s", 0.002, 0.0, 10.0, "m^4/s",
             "k_r: repulsive potential gain, u = k_r l (1/d - 1/d_0) / d^3");
      f.real(repulsion_range_m, "repulsion_range_m", 0.3, 0.0, 5.0, "m", "d_0: range of the repulsive potential");
      f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)");
      shape.fields(f);
      drift.fields(f);
      f.real(settled_from_s, "settled_from_s", 1e6, 0.0, 1e6, "s",
             "from this time shape_error_m is also reported as shape_error_settled_m");
      f.boolean(same_snapshot, "same_snapshot", false,
                "relative positions from one snapshot: own point as old as the neighbour's");
    }
  };

  explicit ApfFormation(Params p) : p_(std::move(p)) {}

  static control::ControllerDescription describe() {
    return {"apf_formation", "weighted",
            "Baseline of thesis Fig. 3.27: offset consensus (ref. [69], Eq. 4.90) plus repulsive potentials "
            "(ref. [70]): u_i = -k sum_j ((x_i-x_j)-(p_i-p_j)) + k_r sum_j (1/d-1/d0)/d^2 (x_i-x_j)/d for d < d0.",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    group_ = ctx.group;
    places_ = p_.shape.places(group_.size());
    history_.clear();
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 p = in.controlledPoint();
    history_.record(in.t_s, p, 30.0);
    const Vec2 mine = placeOf(in.self);
    Vec2 u{0.0, 0.0};
    double worst = 0.0, squares = 0.0;
    for (const auto& n : in.neighbours) {
      const Vec2 own = p_.same_snapshot ? history_.at(in.t_s - n.age_s) : p;
      const Vec2 l = own - in.controlledPoint(n.pose);  // x_i - x_j
      const Vec2 wanted = mine - placeOf(n.id);
      u -= (l - wanted) * p_.gain_1_s;
      const double d = norm(l);
      if (d < p_.repulsion_range_m && d > 0.0) {
        u += l * (p_.repulsion_gain_m4_s * (1.0 / d - 1.0 / p_.repulsion_range_m) / (d * d * d));
      }
      const double e = d - norm(wanted);
      worst = std::max(worst, std::abs(e));
      squares += e * e;
    }
    if (p_.drift.activeAt(in.t_s)) u += p_.drift.velocity_m_s;
    const double speed = norm(u);
    if (speed > p_.max_speed_m_s) u = u * (p_.max_speed_m_s / speed);
    control::ControlOutput out;
    out.command = control::Command::velocity(u);
    out.diagnostics.push_back({"shape_error_m", worst});
    if (in.t_s >= p_.settled_from_s) out.diagnostics.push_back({"shape_error_settled_m", worst});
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

  Params p_;
  std::vector<RobotId> group_;
  std::vector<Vec2> places_;
  OwnHistory history_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::ApfFormation);
