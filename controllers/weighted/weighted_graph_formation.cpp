// SPDX-License-Identifier: GPL-3.0-or-later
// weighted_graph_formation: formation by a weighted graph (thesis §3.4), on the controlled points:
//     u_i = v_0(t) + g [ sum_j w_ij (x_j - x_i) + sum_v w_iv (x_v - x_i) ]          (Eq. 3.79)
// with w_ij = α_ij (1 - csch²((‖l_ij‖ - δ)/K_ij)) (Eq. 3.86), K_ij from the desired distance D_ij of
// the two robots' places in the shape (Eq. 3.83), so the edge tension (Eq. 3.81) is smallest at
// D_ij and infinite at δ. Obstacles within the sensing distance add a virtual agent at their closest
// surface point (Eq. 3.96, K_v, α_pv), whose weight is clipped at zero: always repulsive. The robots
// take their places by virtual relabeling (Table 3.1) and learn the teammates they do not see by
// hop-count data broadcasting (§3.4.3). v_0 is the common velocity over [drift_start_s, drift_end_s).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

#include "consensus/formation_shapes.hpp"
#include "weighted/broadcast.hpp"
#include "weighted/edge_tension.hpp"
#include "weighted/obstacle_points.hpp"
#include "weighted/own_history.hpp"
#include "weighted/relabeling.hpp"

namespace morepucks::controllers {

class WeightedGraphFormation final : public control::ControlFunction {
 public:
  explicit WeightedGraphFormation(const control::ParamSet& p)
      : gain_(p.real("gain_1_s")),
        alpha_(p.real("alpha")),
        delta_(p.real("delta_m")),
        max_speed_(p.real("max_speed_m_s")),
        shape_(p.text("shape")),
        radius_(p.real("radius_m")),
        spacing_(p.real("spacing_m")),
        phase_(p.real("phase_rad")),
        custom_(p.realList("offsets_m")),
        drift_{p.real("drift_x_m_s"), p.real("drift_y_m_s")},
        drift_start_(p.real("drift_start_s")),
        drift_end_(p.real("drift_end_s")),
        sensing_(p.real("obstacle_sensing_m")),
        obstacle_(EdgeTension{p.real("alpha_obstacle"), p.real("obstacle_delta_m"), p.real("obstacle_k_m")}),
        relabeling_(p.boolean("relabeling")),
        hysteresis_(p.real("relabel_hysteresis_m2")),
        broadcast_(p.boolean("broadcast")),
        broadcast_age_(p.real("broadcast_max_age_s")),
        snapshot_(p.boolean("same_snapshot")),
        settled_from_(p.real("settled_from_s")),
        walls_(p.boolean("walls_as_obstacles")) {
    if (obstacle_.k_m <= 0.0) {  // auto: the weight reaches zero exactly at the sensing distance
      obstacle_.k_m = std::max(sensing_ - obstacle_.delta_m, 1e-3) / kTensionZeroArgument;
    }
  }

  static control::ControllerInfo describe() {
    using control::ParamSpec;
    return {"weighted_graph_formation",
            "weighted",
            "Formation by a weighted graph (thesis §3.4, Eqs. 3.79-3.96): u_i = v0 + g sum_j w_ij (x_j - x_i), "
            "w_ij = alpha (1 - csch^2((l - delta)/K_ij)), K_ij from the desired distance (Eq. 3.83); obstacles as "
            "repulsive virtual agents; virtual relabeling (Table 3.1); hop-count data broadcasting.",
            {ParamSpec::real("gain_1_s", 0.1, 0.0, 100.0, "1/s",
                             "g: time scale of Eq. 3.79 (the thesis has none; scales every weight for the e-puck)"),
             ParamSpec::real("alpha", 1.0, 0.0, 1000.0, "", "alpha_ij: weight of the robot-robot edges (Eq. 3.86)"),
             ParamSpec::real("delta_m", 0.15, 0.0, 5.0, "m", "delta: safety distance between controlled points"),
             ParamSpec::real("max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)"),
             ParamSpec::text("shape", "ring", {"ring", "line", "grid", "custom"}, "desired shape"),
             ParamSpec::real("radius_m", 0.3, 0.0, 5.0, "m", "ring radius"),
             ParamSpec::real("spacing_m", 0.2, 0.0, 5.0, "m", "line/grid spacing"),
             ParamSpec::real("phase_rad", 0.0, -10.0, 10.0, "rad", "angle of the first ring position"),
             ParamSpec::realList("offsets_m", {}, 0, 2 * 1000, -10.0, 10.0, "m",
                                 "custom shape: x0, y0, x1, y1, ... (D_ij are the distances between these places)"),
             ParamSpec::real("drift_x_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, x"),
             ParamSpec::real("drift_y_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, y"),
             ParamSpec::real("drift_start_s", 0.0, 0.0, 1e6, "s", "the common velocity applies from this time"),
             ParamSpec::real("drift_end_s", 1e6, 0.0, 1e6, "s", "... until this time"),
             ParamSpec::real("obstacle_sensing_m", 0.15, 0.0, 5.0, "m",
                             "d_sens: obstacle surfaces within this distance of the controlled point are perceived"),
             ParamSpec::real("obstacle_delta_m", 0.1, 0.0, 5.0, "m", "delta_o: safety distance to an obstacle surface"),
             ParamSpec::real("obstacle_k_m", 0.0, 0.0, 5.0, "m",
                             "K_v (Eq. 3.96); 0: (d_sens - delta_o)/asinh(1), the weight vanishing at d_sens"),
             ParamSpec::real("alpha_obstacle", 1.0, 0.0, 1000.0, "", "alpha_pv: weight of the virtual edges"),
             ParamSpec::boolean("walls_as_obstacles", true, "the arena walls are perceived like obstacle surfaces"),
             ParamSpec::boolean("relabeling", true, "virtual relabeling (Table 3.1) once every teammate is known"),
             ParamSpec::real("relabel_hysteresis_m2", 0.001, 0.0, 10.0, "m^2",
                             "relabel only when the fit residual drops by more than this"),
             ParamSpec::boolean("broadcast", true, "hop-count data broadcasting of known relative positions"),
             ParamSpec::real("broadcast_max_age_s", 0.5, 0.0, 60.0, "s", "a relayed position is dropped after this"),
             ParamSpec::real("settled_from_s", 1e6, 0.0, 1e6, "s",
                             "from this time shape_error_m is also reported as shape_error_settled_m"),
             ParamSpec::boolean("same_snapshot", false,
                                "relative positions from one snapshot: own point as old as the neighbour's")},
            control::ViewScope::neighbourhood,
            control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    self_ = ctx.self;
    group_ = ctx.group;
    places_ = formationOffsets(shape_, group_.size(), radius_, spacing_, phase_, custom_);
    requirePlacesApart();
    assignment_.resize(group_.size());
    for (std::size_t k = 0; k < assignment_.size(); ++k) {
      assignment_[k] = k;
    }
    table_.reset(ctx.self, broadcast_age_);
    history_.clear();
    latched_error_.reset();
    relabels_ = 0;
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 p = in.controlledPoint();
    history_.record(in.t_s, p, 30.0);
    std::vector<std::pair<RobotId, Vec2>> measured;
    for (const auto& n : in.neighbours) {
      const Vec2 own = snapshot_ ? history_.at(in.t_s - n.age_s) : p;
      measured.emplace_back(n.id, in.controlledPoint(n.pose) - own);
    }
    std::map<RobotId, Vec2> known(measured.begin(), measured.end());
    control::ControlOutput out;
    if (broadcast_) {
      table_.observe(in.t_s, measured);
      for (const auto& m : in.inbox) {
        table_.receive(in.t_s, m);
      }
      for (const auto& [id, k] : table_.known()) {
        known.emplace(id, k.relative_m);
      }
      out.outbox = table_.packets();
    }
    if (relabeling_) {
      relabelFrom(known);
    }
    Vec2 u{0.0, 0.0};
    double closest = std::numeric_limits<double>::infinity();
    for (const auto& [id, rel] : known) {
      const auto j = rankOf(id);
      if (!j) continue;
      const double l = norm(rel);
      closest = std::min(closest, l);
      u += rel * (gain_ * edgeWeight(edge(*rankOf(self_), *j), l));
    }
    double obstacle_distance = std::numeric_limits<double>::infinity();
    if (in.arena != nullptr) {
      if (!in.arena->obstacles.empty()) obstacle_distance = in.arena->distanceToObstacles(p);  // walls aside
      for (const auto& v : perceiveObstacles(*in.arena, p, sensing_, walls_)) {
        Vec2 rel = v.position_m - p;
        if (v.distance_m < 0.0) rel = rel * -1.0;  // inside: the mirrored agent pushes towards the surface
        const double w = std::min(0.0, edgeWeight(obstacle_, std::abs(v.distance_m)));
        u += rel * (gain_ * w);
      }
    }
    if (in.t_s >= drift_start_ && in.t_s < drift_end_) {
      u += drift_;
    }
    const double speed = norm(u);
    if (speed > max_speed_) u = u * (max_speed_ / speed);
    out.command = control::Command::velocity(u);
    addDiagnostics(in, known, closest, obstacle_distance, out);
    return out;
  }

 private:
  std::optional<std::size_t> rankOf(RobotId id) const {
    const auto it = std::lower_bound(group_.begin(), group_.end(), id);
    if (it == group_.end() || *it != id) return std::nullopt;
    return static_cast<std::size_t>(it - group_.begin());
  }

  double desired(std::size_t i, std::size_t j) const {
    return distance(places_[assignment_[i]], places_[assignment_[j]]);
  }

  EdgeTension edge(std::size_t i, std::size_t j) const { return edgeForDistance(alpha_, desired(i, j), delta_); }

  // Eq. 3.83 needs D_ij > δ for every pair: a shape with two places within δ cannot be formed.
  void requirePlacesApart() const {
    for (std::size_t a = 0; a < places_.size(); ++a) {
      for (std::size_t b = a + 1; b < places_.size(); ++b) {
        const double d = distance(places_[a], places_[b]);
        if (!(d > delta_)) {
          throw ParameterError(fmt::format(
              "shape (offsets_m / radius_m / spacing_m): places {} and {} are {:.4g} m apart, not more than delta_m = "
              "{:.4g} m",
              a, b, d, delta_));
        }
      }
    }
  }

  // Same value on every robot that holds the same assignment (rank -> place), exact in a double.
  double labelHash() const {
    std::uint64_t h = 0;
    for (const std::size_t place : assignment_) {
      h = (h * 1000003u + place + 1u) % 2147483647u;
    }
    return static_cast<double>(h);
  }

  // Every teammate known (self at the origin of the relative frame): relabel them all.
  void relabelFrom(const std::map<RobotId, Vec2>& known) {
    if (known.size() + 1 != group_.size()) return;
    std::vector<Vec2> robots(group_.size());
    for (const auto& [id, rel] : known) {
      const auto k = rankOf(id);
      if (!k) return;
      robots[*k] = rel;
    }
    robots[*rankOf(self_)] = Vec2{0.0, 0.0};
    const auto next = relabel(robots, places_, assignment_, hysteresis_);
    if (next != assignment_) {
      assignment_ = next;
      ++relabels_;
    }
  }

  void addDiagnostics(const control::ControlInput& in, const std::map<RobotId, Vec2>& known, double closest,
                      double obstacle_distance, control::ControlOutput& out) {
    // Every pair among the robots this one knows (itself included): the shape and the energy it sees.
    std::vector<std::pair<std::size_t, Vec2>> team{{*rankOf(self_), Vec2{0.0, 0.0}}};
    for (const auto& [id, rel] : known) {
      if (const auto k = rankOf(id)) team.emplace_back(*k, rel);
    }
    double worst = 0.0, squares = 0.0, energy = 0.0;
    std::size_t pairs = 0;
    for (std::size_t a = 0; a < team.size(); ++a) {
      for (std::size_t b = a + 1; b < team.size(); ++b) {
        const double l = distance(team[a].second, team[b].second);
        const double e = l - desired(team[a].first, team[b].first);
        worst = std::max(worst, std::abs(e));
        squares += e * e;
        energy += edgeEnergy(edge(team[a].first, team[b].first), l);
        ++pairs;
      }
    }
    const bool drifting = norm(drift_) > 0.0 && in.t_s >= drift_start_;
    if (!drifting) latched_error_ = worst;
    auto& d = out.diagnostics;
    d.push_back({"shape_error_m", worst});
    if (in.t_s >= settled_from_) d.push_back({"shape_error_settled_m", worst});
    d.push_back({"pair_distance_mse_m2", pairs > 0 ? squares / static_cast<double>(pairs) : 0.0});
    d.push_back({"tension_energy", energy});
    // From the drift's start on: its max over robots and ticks is the worst view just before the move.
    if (drifting && latched_error_) d.push_back({"shape_error_before_drift_m", *latched_error_});
    if (drifting && in.t_s < drift_end_) d.push_back({"shape_error_moving_m", worst});
    if (std::isfinite(closest)) d.push_back({"closest_teammate_m", closest});
    if (std::isfinite(obstacle_distance)) d.push_back({"closest_obstacle_m", obstacle_distance});
    d.push_back({"known_teammates", static_cast<double>(known.size())});
    d.push_back({"relabels", static_cast<double>(relabels_)});
    d.push_back({"label_hash", labelHash()});
    if (broadcast_) {
      d.push_back({"broadcast_dropped", static_cast<double>(table_.dropped())});
      d.push_back({"broadcast_unsent", static_cast<double>(table_.unsent())});
    }
  }

  double gain_;
  double alpha_;
  double delta_;
  double max_speed_;
  std::string shape_;
  double radius_;
  double spacing_;
  double phase_;
  std::vector<double> custom_;
  Vec2 drift_;
  double drift_start_;
  double drift_end_;
  double sensing_;
  EdgeTension obstacle_;
  bool relabeling_;
  double hysteresis_;
  bool broadcast_;
  double broadcast_age_;
  bool snapshot_;
  double settled_from_;
  bool walls_;
  RobotId self_;
  std::vector<RobotId> group_;
  std::vector<Vec2> places_;
  std::vector<std::size_t> assignment_;  // rank -> place
  BroadcastTable table_;
  OwnHistory history_;
  std::optional<double> latched_error_;
  int relabels_ = 0;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::WeightedGraphFormation);
