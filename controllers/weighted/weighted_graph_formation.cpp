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
  struct Params {
    double gain_1_s;
    double alpha;
    double delta_m;
    double max_speed_m_s;
    FormationShapeParams shape;
    FormationDriftParams drift;
    double obstacle_sensing_m;
    double obstacle_delta_m;
    double obstacle_k_m;
    double alpha_obstacle;
    bool walls_as_obstacles;
    bool relabeling;
    double relabel_hysteresis_m2;
    bool broadcast;
    double broadcast_max_age_s;
    double settled_from_s;
    bool same_snapshot;
    void fields(control::ParamFields& f) {
      f.real(gain_1_s, "gain_1_s", 0.1, 0.0, 100.0, "1/s",
             "g: time scale of Eq. 3.79 (the thesis has none; scales every weight for the e-puck)");
      f.real(alpha, "alpha", 1.0, 0.0, 1000.0, "", "alpha_ij: weight of the robot-robot edges (Eq. 3.86)");
      f.real(delta_m, "delta_m", 0.15, 0.0, 5.0, "m", "delta: safety distance between controlled points");
      f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit (direction kept)");
      shape.fields(f, "custom shape: x0, y0, x1, y1, ... (D_ij are the distances between these places)");
      drift.fields(f);
      f.real(obstacle_sensing_m, "obstacle_sensing_m", 0.15, 0.0, 5.0, "m",
             "d_sens: obstacle surfaces within this distance of the controlled point are perceived");
      f.real(obstacle_delta_m, "obstacle_delta_m", 0.1, 0.0, 5.0, "m",
             "delta_o: safety distance to an obstacle surface");
      f.real(obstacle_k_m, "obstacle_k_m", 0.0, 0.0, 5.0, "m",
             "K_v (Eq. 3.96); 0: (d_sens - delta_o)/asinh(1), the weight vanishing at d_sens");
      f.real(alpha_obstacle, "alpha_obstacle", 1.0, 0.0, 1000.0, "", "alpha_pv: weight of the virtual edges");
      f.boolean(walls_as_obstacles, "walls_as_obstacles", true, "the arena walls are perceived like obstacle surfaces");
      f.boolean(relabeling, "relabeling", true, "virtual relabeling (Table 3.1) once every teammate is known");
      f.real(relabel_hysteresis_m2, "relabel_hysteresis_m2", 0.001, 0.0, 10.0, "m^2",
             "relabel only when the fit residual drops by more than this");
      f.boolean(broadcast, "broadcast", true, "hop-count data broadcasting of known relative positions");
      f.real(broadcast_max_age_s, "broadcast_max_age_s", 0.5, 0.0, 60.0, "s",
             "a relayed position is dropped after this");
      f.real(settled_from_s, "settled_from_s", 1e6, 0.0, 1e6, "s",
             "from this time shape_error_m is also reported as shape_error_settled_m");
      f.boolean(same_snapshot, "same_snapshot", false,
                "relative positions from one snapshot: own point as old as the neighbour's");
    }
  };

  explicit WeightedGraphFormation(const Params& p)
      : p_(p), obstacle_(EdgeTension{p.alpha_obstacle, p.obstacle_delta_m, p.obstacle_k_m}) {
    if (obstacle_.k_m <= 0.0) {  // auto: the weight reaches zero exactly at the sensing distance
      obstacle_.k_m = std::max(p_.obstacle_sensing_m - obstacle_.delta_m, 1e-3) / kTensionZeroArgument;
    }
  }

  static control::ControllerDescription describe() {
    return {"weighted_graph_formation", "weighted",
            "Formation by a weighted graph (thesis §3.4, Eqs. 3.79-3.96): u_i = v0 + g sum_j w_ij (x_j - x_i), "
            "w_ij = alpha (1 - csch^2((l - delta)/K_ij)), K_ij from the desired distance (Eq. 3.83); obstacles as "
            "repulsive virtual agents; virtual relabeling (Table 3.1); hop-count data broadcasting.",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    self_ = ctx.self;
    group_ = ctx.group;
    places_ = p_.shape.places(group_.size());
    requirePlacesApart();
    assignment_.resize(group_.size());
    for (std::size_t k = 0; k < assignment_.size(); ++k) {
      assignment_[k] = k;
    }
    table_.reset(ctx.self, p_.broadcast_max_age_s);
    history_.clear();
    latched_error_.reset();
    relabels_ = 0;
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 p = in.controlledPoint();
    history_.record(in.t_s, p, 30.0);
    std::vector<std::pair<RobotId, Vec2>> measured;
    for (const auto& n : in.neighbours) {
      const Vec2 own = p_.same_snapshot ? history_.at(in.t_s - n.age_s) : p;
      measured.emplace_back(n.id, in.controlledPoint(n.pose) - own);
    }
    std::map<RobotId, Vec2> known(measured.begin(), measured.end());
    control::ControlOutput out;
    if (p_.broadcast) {
      table_.observe(in.t_s, measured);
      for (const auto& m : in.inbox) {
        table_.receive(in.t_s, m);
      }
      for (const auto& [id, k] : table_.known()) {
        known.emplace(id, k.relative_m);
      }
      out.outbox = table_.packets();
    }
    if (p_.relabeling) {
      relabelFrom(known);
    }
    Vec2 u{0.0, 0.0};
    double closest = std::numeric_limits<double>::infinity();
    for (const auto& [id, rel] : known) {
      const auto j = rankOf(id);
      if (!j) continue;
      const double l = norm(rel);
      closest = std::min(closest, l);
      u += rel * (p_.gain_1_s * edgeWeight(edge(*rankOf(self_), *j), l));
    }
    double obstacle_distance = std::numeric_limits<double>::infinity();
    if (in.arena != nullptr) {
      if (!in.arena->obstacles.empty()) obstacle_distance = in.arena->distanceToObstacles(p);  // walls aside
      for (const auto& v : perceiveObstacles(*in.arena, p, p_.obstacle_sensing_m, p_.walls_as_obstacles)) {
        Vec2 rel = v.position_m - p;
        if (v.distance_m < 0.0) rel = rel * -1.0;  // inside: the mirrored agent pushes towards the surface
        const double w = std::min(0.0, edgeWeight(obstacle_, std::abs(v.distance_m)));
        u += rel * (p_.gain_1_s * w);
      }
    }
    if (p_.drift.activeAt(in.t_s)) {
      u += p_.drift.velocity_m_s;
    }
    const double speed = norm(u);
    if (speed > p_.max_speed_m_s) u = u * (p_.max_speed_m_s / speed);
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

  EdgeTension edge(std::size_t i, std::size_t j) const { return edgeForDistance(p_.alpha, desired(i, j), p_.delta_m); }

  // Eq. 3.83 needs D_ij > δ for every pair: a shape with two places within δ cannot be formed.
  void requirePlacesApart() const {
    for (std::size_t a = 0; a < places_.size(); ++a) {
      for (std::size_t b = a + 1; b < places_.size(); ++b) {
        const double d = distance(places_[a], places_[b]);
        if (!(d > p_.delta_m)) {
          throw ParameterError(fmt::format(
              "shape (offsets_m / radius_m / spacing_m): places {} and {} are {:.4g} m apart, not more than delta_m = "
              "{:.4g} m",
              a, b, d, p_.delta_m));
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
    const auto next = relabel(robots, places_, assignment_, p_.relabel_hysteresis_m2);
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
    const bool drifting = norm(p_.drift.velocity_m_s) > 0.0 && in.t_s >= p_.drift.start_s;
    if (!drifting) latched_error_ = worst;
    auto& d = out.diagnostics;
    d.push_back({"shape_error_m", worst});
    if (in.t_s >= p_.settled_from_s) d.push_back({"shape_error_settled_m", worst});
    d.push_back({"pair_distance_mse_m2", pairs > 0 ? squares / static_cast<double>(pairs) : 0.0});
    d.push_back({"tension_energy", energy});
    // From the drift's start on: its max over robots and ticks is the worst view just before the move.
    if (drifting && latched_error_) d.push_back({"shape_error_before_drift_m", *latched_error_});
    if (drifting && in.t_s < p_.drift.end_s) d.push_back({"shape_error_moving_m", worst});
    if (std::isfinite(closest)) d.push_back({"closest_teammate_m", closest});
    if (std::isfinite(obstacle_distance)) d.push_back({"closest_obstacle_m", obstacle_distance});
    d.push_back({"known_teammates", static_cast<double>(known.size())});
    d.push_back({"relabels", static_cast<double>(relabels_)});
    d.push_back({"label_hash", labelHash()});
    if (p_.broadcast) {
      d.push_back({"broadcast_dropped", static_cast<double>(table_.dropped())});
      d.push_back({"broadcast_unsent", static_cast<double>(table_.unsent())});
    }
  }

  Params p_;
  EdgeTension obstacle_;  // from the obstacle parameters, K_v resolved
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
