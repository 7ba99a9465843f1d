// SPDX-License-Identifier: GPL-3.0-or-later
// polygon_apf: regular-polygon formation by artificial potentials, thesis §3.2 (Eqs. 3.3, 3.19):
//     u_i = f_ci + sum_j f_aij + f_oi - b (x_i' - v_f)
// on double integrators (or e-pucks through feedback linearisation of the point ahead), with the
// random alignment-breaking perturbation of §3.2.1, and arbitrary shapes through the bijective
// transformation of §3.2.3: positions are mapped into the polygon's plane (u, v), the law is computed
// there and the acceleration mapped back with the zone's linear part.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <utility>

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"
#include "morepucks/control/robot_model.hpp"
#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

#include "polygon/polygon_potentials.hpp"
#include "polygon/shape_transform.hpp"

namespace morepucks::controllers {

using polygon::PolygonGoal;

class PolygonApf final : public control::ControlFunction {
 public:
  struct Params {
    Vec2 center_m;
    double side_m;
    double vertex_angle_rad;
    polygon::PolygonGains gains;
    std::string orientation;
    double perturbation_m_s2;
    double alignment_tol_rad;
    double formed_tol_m;
    std::vector<double> offsets_m;
    Vec2 velocity_m_s;
    double move_from_s;
    void fields(control::ParamFields& f) {
      f.real(center_m.x, "center_x_m", 1.0, -10.0, 10.0, "m", "x_c: circumcentre, x (shape: reference of offsets_m)");
      f.real(center_m.y, "center_y_m", 0.75, -10.0, 10.0, "m", "x_c: circumcentre, y");
      f.real(side_m, "side_m", 0.3, 0.001, 5.0, "m", "L: side of the polygon (Eq. 3.2); unused with offsets_m");
      f.real(vertex_angle_rad, "vertex_angle_rad", 0.0, -10.0, 10.0, "rad",
             "x* = x_c + R (cos a, sin a): the vertex that orients the polygon");
      f.real(gains.kc, "kc_1_s2", 80.0, 0.0, 1e4, "1/s^2", "K_c: centre potential (Eq. 3.5), unit mass");
      f.real(gains.ka, "ka_1_s2", 100.0, 0.0, 1e4, "1/s^2", "K_a: inter-agent repulsion within L (Eq. 3.7)");
      f.real(gains.ko, "ko_1_s2", 30.0, 0.0, 1e4, "1/s^2", "K_o: orientation potential in S* (Eq. 3.21)");
      f.real(gains.b, "b_1_s", 10.0, 0.0, 1e3, "1/s", "b: damping of the law (Eq. 3.3); not the model's damping_1_s");
      f.text(orientation, "orientation", "nearest", {"all", "nearest", "gated", "off"},
             "all: f_o on every agent in S* (the thesis); nearest: only on the agent in S* nearest x*; "
             "gated: only once the polygon has formed up to its orientation; off: no f_o");
      f.real(perturbation_m_s2, "perturbation_m_s2", 0.05, 0.0, 100.0, "m/s^2",
             "random force breaking an alignment with x_c and an agent within L (§3.2.1); 0: none");
      f.real(alignment_tol_rad, "alignment_tol_rad", 0.01, 0.0, 1.0, "rad",
             "angle under which two agents count as aligned");
      f.real(formed_tol_m, "formed_tol_m", 0.01, 0.0, 1.0, "m", "tolerance of the formed_at_s diagnostic");
      f.realList(offsets_m, "offsets_m", {}, 0, std::size_t{2} * 1000, -10.0, 10.0, "m",
                 "desired shape: places x0, y0, x1, y1, ... relative to the centre (empty: the polygon)");
      f.real(velocity_m_s.x, "velocity_x_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, x");
      f.real(velocity_m_s.y, "velocity_y_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, y");
      f.real(move_from_s, "move_from_s", 0.0, 0.0, 1e5, "s", "when the common velocity starts");
    }
  };

  explicit PolygonApf(Params p) : p_(std::move(p)) {
    if (p_.offsets_m.size() % 2 != 0) {
      throw ParameterError(fmt::format("offsets_m needs x, y pairs, got {} values", p_.offsets_m.size()));
    }
  }

  static control::ControllerDescription describe() {
    return {"polygon_apf", "polygon",
            "Regular polygon by artificial potentials, oriented, deformed to any shape (thesis §3.2, Eqs. 3.3, 3.19, "
            "3.22-3.36). Parameters: kc_1_s2 = K_c, ka_1_s2 = K_a, ko_1_s2 = K_o, b_1_s = b, side_m = L, "
            "(center_x_m, center_y_m) = x_c (shapes: only the reference of offsets_m; x'_c is chosen automatically), "
            "x* = x_c + R (cos, sin)(vertex_angle_rad), "
            "S_R = the channel's sensing range; n = the active group (shape: the number of places).",
            control::ViewScope::neighbourhood, control::CommandKind::acceleration};
  }

  void reset(const control::ResetContext& ctx) override {
    rng_.seed(ctx.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(ctx.self.value));
    push_sign_ = 0.0;
    gate_open_ = false;
    formed_since_.reset();
    places_.clear();
    transform_.reset();
    for (std::size_t k = 0; k + 1 < p_.offsets_m.size(); k += 2) {
      places_.push_back(p_.center_m + Vec2{p_.offsets_m[k], p_.offsets_m[k + 1]});
    }
    if (places_.empty()) {
      return;
    }
    if (ctx.group.size() != places_.size()) {
      throw ParameterError(
          fmt::format("offsets_m gives {} places for a group of {} robots", places_.size(), ctx.group.size()));
    }
    if (places_.size() == 1) {
      return;  // one robot: it goes to its place (a polygon of one vertex at x_c = the place)
    }
    const Vec2 c = polygon::ShapeTransform::chooseCenter(places_);
    double r = 0.0;
    for (const Vec2& p : places_) {
      r += distance(p, c) / static_cast<double>(places_.size());
    }
    transform_.emplace(places_, c, r);
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 shift = p_.velocity_m_s * std::max(0.0, in.t_s - p_.move_from_s);
    const Vec2 v_f = in.t_s >= p_.move_from_s ? p_.velocity_m_s : Vec2{};
    std::vector<Vec2> others;
    for (const auto& nb : in.neighbours) {
      others.push_back(in.controlledPoint(nb.pose));
    }
    const Vec2 self = in.controlledPoint();
    control::ControlOutput out =
        transform_ ? stepShape(in, self, others, shift, v_f) : stepPolygon(in, self, others, shift, v_f);
    if (in.model != nullptr) {  // the model's acceleration cap, direction kept
      const double a = norm(out.command.planar);
      if (a > in.model->max_accel_m_s2) {
        out.command.planar = out.command.planar * (in.model->max_accel_m_s2 / a);
      }
    }
    return out;
  }

 private:
  PolygonGoal goalFor(std::size_t n, Vec2 shift) const {
    if (places_.size() == 1) {
      return {places_.front() + shift, p_.side_m, p_.vertex_angle_rad, 1};
    }
    return {p_.center_m + shift, p_.side_m, p_.vertex_angle_rad, n};
  }

  std::size_t groupSize(const control::ControlInput& in) const {
    return std::max<std::size_t>(1, in.active.empty() ? in.group_size : in.active.size());
  }

  control::ControlOutput stepPolygon(const control::ControlInput& in, Vec2 self, const std::vector<Vec2>& others,
                                     Vec2 shift, Vec2 v_f) {
    const PolygonGoal goal = goalFor(groupSize(in), shift);
    control::ControlOutput out;
    out.command = control::Command::acceleration(law(goal, self, others, in.point_velocity - v_f));
    std::vector<Vec2> all = others;
    all.push_back(self);
    const bool formed = all.size() == goal.n && polygon::polygonFormed(all, goal, p_.formed_tol_m);
    reportFormed(out, formed, in.t_s);
    std::vector<Vec2> vertices;
    for (std::size_t k = 0; k < goal.n; ++k) {
      const double a = goal.vertex_angle_rad + kTwoPi * static_cast<double>(k) / static_cast<double>(goal.n);
      vertices.push_back(goal.center_m + Vec2{std::cos(a), std::sin(a)} * goal.circumradius_m());
    }
    reportTarget(out, self, vertices);
    return out;
  }

  control::ControlOutput stepShape(const control::ControlInput& in, Vec2 self, const std::vector<Vec2>& others,
                                   Vec2 shift, Vec2 v_f) {
    const auto& T = *transform_;
    const PolygonGoal goal{T.center(), T.side_m(), T.firstVertexAngle_rad(), T.vertices().size()};
    const Vec2 self_uv = T.toPolygon(self - shift);
    std::vector<Vec2> others_uv;
    others_uv.reserve(others.size());
    for (const Vec2& p : others) {
      others_uv.push_back(T.toPolygon(p - shift));
    }
    const polygon::Mat2 J = T.jacobianAt(self_uv);
    const Vec2 v_uv = J.inverse() * (in.point_velocity - v_f);
    control::ControlOutput out;
    out.command = control::Command::acceleration(J * law(goal, self_uv, others_uv, v_uv));
    // Hausdorff distance between the robots and the places: every place taken to within it.
    std::vector<Vec2> all = others;
    all.push_back(self);
    double err = 0.0;
    for (const Vec2& q : T.places()) {
      double d = std::numeric_limits<double>::infinity();
      for (const Vec2& p : all) {
        d = std::min(d, distance(p, q + shift));
      }
      err = std::max(err, d);
    }
    for (const Vec2& p : all) {
      double d = std::numeric_limits<double>::infinity();
      for (const Vec2& q : T.places()) {
        d = std::min(d, distance(p, q + shift));
      }
      err = std::max(err, d);
    }
    out.diagnostics.push_back({"shape_error_m", err});
    reportFormed(out, all.size() == T.places().size() && err <= p_.formed_tol_m, in.t_s);
    std::vector<Vec2> places;
    for (const Vec2& q : T.places()) {
      places.push_back(q + shift);
    }
    reportTarget(out, self, places);
    return out;
  }

  // Eq. 3.19 in the polygon's plane, for the agent at x with velocity v (relative to the formation's).
  Vec2 law(const PolygonGoal& goal, Vec2 x, const std::vector<Vec2>& others, Vec2 v) {
    Vec2 u = polygon::centreForce(x, goal, p_.gains.kc) - v * p_.gains.b;
    for (const Vec2& o : others) {
      u += polygon::pairForce(x, o, goal, p_.gains.ka);
    }
    if (orientationApplies(goal, x, others)) {
      u += polygon::orientationForce(x, goal, p_.gains.ko);
    }
    return u + perturbation(goal, x, others);
  }

  bool orientationApplies(const PolygonGoal& goal, Vec2 x, const std::vector<Vec2>& others) {
    if (p_.orientation == "off" || !goal.inOrientationRegion(x)) {
      return false;
    }
    if (p_.orientation == "nearest") {
      const double mine = distance(x, goal.vertexTarget());
      return std::none_of(others.begin(), others.end(), [&](Vec2 o) {
        return goal.inOrientationRegion(o) && distance(o, goal.vertexTarget()) < mine;
      });
    }
    if (p_.orientation == "gated" && !gate_open_) {
      std::vector<Vec2> all = others;
      all.push_back(x);
      gate_open_ = all.size() == goal.n && polygon::polygonShaped(all, goal, p_.formed_tol_m);
      return gate_open_;
    }
    return true;
  }

  // §3.2.1: an agent aligned with x_c and with an agent it interacts with, on the same side of x_c,
  // pushes itself sideways, with a random sign drawn when the alignment begins.
  Vec2 perturbation(const PolygonGoal& goal, Vec2 x, const std::vector<Vec2>& others) {
    if (p_.perturbation_m_s2 <= 0.0 || goal.n <= 1) {  // n = 1: x_c is the goal, nothing to break
      return {};
    }
    const Vec2 a = x - goal.center_m;
    bool aligned = norm(a) < 1e-9;
    for (const Vec2& o : others) {
      const Vec2 b = o - goal.center_m;
      // The same side of x_c only: agents on opposite sides (the n = 2 goal) are not stuck.
      if (distance(x, o) < goal.side_m && dot(a, b) > 0.0 &&
          std::abs(cross(a, b)) <= std::sin(p_.alignment_tol_rad) * norm(a) * norm(b) + 1e-12) {
        aligned = true;
      }
    }
    if (!aligned) {
      push_sign_ = 0.0;
      return {};
    }
    if (push_sign_ == 0.0) {
      push_sign_ = std::bernoulli_distribution(0.5)(rng_) ? 1.0 : -1.0;
    }
    const Vec2 side = norm(a) < 1e-9 ? Vec2{1.0, 0.0} : Vec2{-a.y, a.x} / norm(a);
    return side * (push_sign_ * p_.perturbation_m_s2);
  }

  // The live view draws the nearest desired position as the robot's target (any robot may take any).
  static void reportTarget(control::ControlOutput& out, Vec2 self, const std::vector<Vec2>& targets) {
    const auto it = std::min_element(targets.begin(), targets.end(),
                                     [&](Vec2 a, Vec2 b) { return distance(a, self) < distance(b, self); });
    if (it != targets.end()) {
      out.diagnostics.push_back({"target_x_m", it->x});
      out.diagnostics.push_back({"target_y_m", it->y});
    }
  }

  void reportFormed(control::ControlOutput& out, bool formed, double t_s) {
    if (!formed) {
      formed_since_.reset();
    } else if (!formed_since_) {
      formed_since_ = t_s;
    }
    out.diagnostics.push_back({"formed", formed ? 1.0 : 0.0});
    // When the current formed streak began; the current time while not formed. Its final value is
    // when the formation formed for good (the run's end when it never did).
    out.diagnostics.push_back({"formed_at_s", formed_since_.value_or(t_s)});
  }

  Params p_;

  std::vector<Vec2> places_;
  std::optional<polygon::ShapeTransform> transform_;
  std::mt19937_64 rng_;
  double push_sign_ = 0.0;
  bool gate_open_ = false;
  std::optional<double> formed_since_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::PolygonApf);
