// SPDX-License-Identifier: GPL-3.0-or-later
// curve_tracking: coordinated tracking of closed curves (thesis §3.3) with admission by message
// passing (§3.3.5): a robot asks to join the first curve of its task list, tries the next when
// refused, and once admitted tracks its curve with the law of curve_law.hpp, spaced from the robots
// on the same curve by their curve abscissae, computed locally from their perceived poses.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"
#include "morepucks/model/geometry.hpp"
#include "morepucks/model/geometry_set.hpp"

#include "curve_admission.hpp"
#include "curve_law.hpp"

namespace morepucks::controllers {
namespace {

using curve::AdmissionRule;
using curve::CurveVariant;
using curve::SpacingLaw;

/// What step() sends: the damped law's steady velocity (for e-pucks and single integrators), or the
/// law of Eq. 3.45 itself, u = F - b x', an acceleration for a point mass x'' = u (Eq. 3.1).
enum class CommandMode { velocity, acceleration };

std::vector<std::string> splitNames(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(' ');
    const auto e = item.find_last_not_of(' ');
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

}  // namespace

class CurveTracking final : public control::ControlFunction {
 public:
  struct Params {
    std::string curves;
    CurveVariant variant;
    int points;
    curve::CurveGains gains;
    double damping_1_s;
    CommandMode command;
    double on_curve_tolerance_m;
    double ring_tolerance_m;
    std::optional<AdmissionRule> admission;
    double max_speed_m_s;
    double curve_rotation_rad_s;
    std::vector<double> rotation_center_m;
    double settle_time_s;
    void fields(control::ParamFields& f) {
      f.text(curves, "curves", "", {},
             "task list: comma-separated names of closed curves of the scenario's geometry, "
             "asked in order; empty: the thesis's ellipse, centre (1, 0.75), semi-axes 0.6 x 0.45 m");
      f.choice(variant, "variant", CurveVariant::discretised,
               {{"implicit", CurveVariant::implicit},
                {"parametric", CurveVariant::parametric},
                {"discretised", CurveVariant::discretised}},
               "implicit f(x) = 0 (Eq. 3.45, circles and ellipses), parametric (Eq. 3.69) or the "
               "discretised law with the ω look-ahead (Eqs. 3.73-3.78)");
      f.integer(points, "points", 400, 3, 100000,
                "discretised: points sampled on the curve, equally spaced (a polyline keeps its own)");
      f.real(gains.k_1_s2, "attraction_gain_1_s2", 100.0, 0.0, 1e4, "1/s^2", "K (Eqs. 3.45, 3.75)");
      f.real(gains.kr_1_s2, "collision_gain_1_s2", 500.0, 0.0, 1e5, "1/s^2", "K_r (Eq. 3.52)");
      f.real(gains.ku_1_s2, "spacing_gain_1_s2", 100.0, 0.0, 1e5, "1/s^2",
             "K_u (Eq. 3.53; the thesis: 500, unstable sampled at 20 Hz: 4 dt K_u / b must stay < 2)");
      f.real(damping_1_s, "damping_1_s", 15.0, 0.1, 1e4, "1/s",
             "b: the damping of Eq. 3.45 (velocity command: the steady velocity (sum of the terms) / b)");
      f.choice(command, "command", CommandMode::velocity,
               {{"velocity", CommandMode::velocity}, {"acceleration", CommandMode::acceleration}},
               "velocity: (sum of the terms) / b, speed-limited; acceleration: Eq. 3.45 as written, "
               "u = sum of the terms - b x' (x' relative to a rotating curve's frame), for a point mass "
               "(double_integrator, damping_1_s 0: x'' = u, Eq. 3.1), whose speed along the curve tends to "
               "omega / b (Eq. 3.64)");
      f.real(gains.omega_m_s2, "omega_m_s2", 1.2, -1e3, 1e3, "m/s^2",
             "ω of Eq. 3.46 (implicit, parametric): speed along the curve ω/b, > 0 counter-clockwise");
      f.integer(gains.omega_points, "omega_points", 5, -1000, 1000,
                "ω of Eq. 3.78 (discretised): look-ahead in points, > 0 counter-clockwise");
      f.real(gains.ds_m, "safety_distance_m", 0.15, 0.0, 2.0, "m", "d_s: f_r acts below this distance");
      f.real(gains.ud_m, "spacing_m", 0.4, 0.01, 10.0, "m",
             "u_d: f_q acts below this curvilinear distance; capacity floor(L / u_d)");
      f.choice(gains.spacing, "spacing_law", SpacingLaw::continuous,
               {{"continuous", SpacingLaw::continuous}, {"thesis", SpacingLaw::thesis}},
               "f_q: thesis Ku (u_i - u_j) inside u_d (jumps at u_d), or continuous "
               "Ku sign (u_d - |u_i - u_j|)");
      f.boolean(gains.yield_to_curve, "yield_to_curve", true,
                "f_r between a robot on the curve and one off it acts only on the one off it (the "
                "thesis: on both; false)");
      f.real(on_curve_tolerance_m, "on_curve_tolerance_m", 0.05, 0.001, 1.0, "m",
             "a robot this close to a curve is on it (f_q, the ring of the admission protocol)");
      f.real(ring_tolerance_m, "ring_tolerance_m", 0.12, 0.001, 1.0, "m",
             "admission: robots this close to a curve form its ring (members pushed aside stay counted)");
      f.choice(admission, "admission", AdmissionRule::counting,
               {{"counting", AdmissionRule::counting}, {"thesis", AdmissionRule::thesis}, {"none", std::nullopt}},
               "counting: the request counts members and reservations around the ring (exact); "
               "thesis: Algorithms 1-2 as written; none: track the first curve, no messages");
      f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 10.0, "m/s",
             "speed limit of the velocity command (direction kept); both: the attraction asks for at most b times it");
      f.real(curve_rotation_rad_s, "curve_rotation_rad_s", 0.0, -10.0, 10.0, "rad/s",
             "the curve rotates as M(t) of Eq. 3.44 about rotation_center_m");
      f.realList(rotation_center_m, "rotation_center_m", {1.0, 0.75}, 2, 2, -1e3, 1e3, "m", "centre of that rotation");
      f.real(settle_time_s, "settle_time_s", 15.0, 0.0, 1e4, "s",
             "settled_curve_error_m is reported from this long after the robot joined");
    }
  };

  explicit CurveTracking(const Params& p)
      : p_(p), names_(splitNames(p.curves)), center_{p.rotation_center_m[0], p.rotation_center_m[1]}, gains_(p.gains) {
    gains_.on_curve_m = p_.on_curve_tolerance_m;
    // The attraction never asks for more than the speed limit, so f_r near a neighbour wins.
    gains_.attraction_cap_m_s2 = p_.damping_1_s * p_.max_speed_m_s;
  }

  static control::ControllerDescription describe() {
    return {"curve_tracking", "curve",
            "Coordinated closed-curve tracking (thesis §3.3), joining by message passing (§3.3.5).",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  void reset(const control::ResetContext& ctx) override {
    self_ = ctx.self;
    joined_t_s_ = ctx.t_s;
    curves_.clear();
    if (names_.empty()) {
      curves_.emplace_back(ClosedCurve::ellipse({1.0, 0.75}, 0.6, 0.45), p_.variant, p_.points, center_,
                           p_.curve_rotation_rad_s);
    }
    for (const auto& name : names_) {
      if (ctx.geometry == nullptr) {
        throw ParameterError(R"(controller "curve_tracking": parameter "curves": no geometry is declared)");
      }
      const ClosedCurve& c = ctx.geometry->curve(name, R"(controller "curve_tracking": parameter "curves")");
      if (p_.variant == CurveVariant::implicit && !c.isImplicit()) {
        throw ParameterError(
            "controller \"curve_tracking\": parameter \"variant\": \"implicit\" needs circles or "
            "ellipses; \"" +
            name + "\" is not one");
      }
      curves_.emplace_back(c, p_.variant, p_.points, center_, p_.curve_rotation_rad_s);
    }
    curve::AdmissionConfig config;
    config.rule = p_.admission.value_or(AdmissionRule::counting);
    config.u_d_m = gains_.ud_m;
    for (const auto& c : curves_) config.capacities.push_back(c.capacity(gains_.ud_m));
    agent_ = std::make_unique<curve::AdmissionAgent>(self_, config);
    last_command_.reset();
  }

  control::ControlOutput step(const control::ControlInput& in) override {
    control::ControlOutput out;
    const Vec2 p = in.controlledPoint();
    std::vector<curve::CurveNeighbour> others;
    for (const auto& n : in.neighbours) others.push_back({n.id.value, in.controlledPoint(n.pose)});
    int index = 0;
    if (p_.admission) {
      std::vector<curve::RingView> views;
      for (std::size_t ci = 0; ci < curves_.size(); ++ci) {
        views.push_back(ringView(static_cast<int>(ci), p, in.t_s, others));
      }
      out.outbox = agent_->step(in.t_s, in.inbox, views);
      if (out.outbox.size() > control::kMaxMessagesPerStep) out.outbox.resize(control::kMaxMessagesPerStep);
      index = agent_->curveIndex();
    }
    // The velocity or acceleration command; on no curve (seeking, refused) the robot stops: a zero
    // velocity, or for a point mass the damping alone, -b x'.
    const bool acceleration = p_.command == CommandMode::acceleration;
    Vec2 v = acceleration ? in.point_velocity * -p_.damping_1_s : Vec2{};
    if (index >= 0) {
      const auto& c = curves_[static_cast<std::size_t>(index)];
      v = command(c.force(self_.value, p, in.t_s, others, gains_), c.frameVelocity(p), in.point_velocity);
      report(out, c, p, in);
    }
    out.command = acceleration ? control::Command::acceleration(v) : control::Command::velocity(v);
    out.diagnostics.push_back({"curve_index", static_cast<double>(index)});
    // One 0/1 diagnostic per curve of the task list (its mean over robots times N counts the
    // members), and on_no_curve = 1 while admitted to none (seeking, refused or retrying).
    for (std::size_t ci = 0; ci < curves_.size(); ++ci) {
      out.diagnostics.push_back({"on_curve_" + std::to_string(ci), index == static_cast<int>(ci) ? 1.0 : 0.0});
    }
    out.diagnostics.push_back({"on_no_curve", index < 0 ? 1.0 : 0.0});
    if (!acceleration) {
      out.diagnostics.push_back({"command_change_m_s", last_command_ ? distance(v, *last_command_) : 0.0});
    }
    last_command_ = v;
    return out;
  }

 private:
  /// The command for the sum of the law's terms `force` (m/s^2) on a curve whose frame moves at
  /// `frame_m_s` here, the robot's point moving at `velocity_m_s`.
  Vec2 command(Vec2 force, Vec2 frame_m_s, Vec2 velocity_m_s) const {
    if (p_.command == CommandMode::acceleration) {
      return force - (velocity_m_s - frame_m_s) * p_.damping_1_s;
    }
    const Vec2 v = force / p_.damping_1_s + frame_m_s;
    const double speed = norm(v);
    return speed > p_.max_speed_m_s ? v * (p_.max_speed_m_s / speed) : v;
  }

  // The ring of curve ci as this robot sees it. Thesis rule: the robots within ring_tolerance_m of
  // the curve (by their poses). Counting rule: the robots that announced they are its members.
  curve::RingView ringView(int ci, Vec2 p, double t, const std::vector<curve::CurveNeighbour>& others) const {
    const auto& c = curves_[static_cast<std::size_t>(ci)];
    const bool counting = *p_.admission == AdmissionRule::counting;
    curve::RingView view;
    view.self_on_curve = counting ? agent_->curveIndex() == ci : c.distance_m(p, t) <= p_.ring_tolerance_m;
    const double s = c.abscissaCcw_m(p, t);
    view.gap_next_m = view.gap_prev_m = c.length_m();
    std::vector<std::pair<double, RobotId>> near;
    for (const auto& n : others) {
      const bool member =
          counting ? agent_->heardMember(ci, RobotId{n.id}, t) : c.distance_m(n.p_m, t) <= p_.ring_tolerance_m;
      if (!member) continue;
      near.emplace_back(distance(p, n.p_m), RobotId{n.id});
      // How far ahead counter-clockwise, in [0, L): the ring's successor is the nearest ahead and its
      // predecessor the nearest behind, however far round the curve they are.
      const double l = c.length_m();
      const double ahead = std::fmod(c.arcCcw_m(s, c.abscissaCcw_m(n.p_m, t)) + l, l);
      if (ahead > 0.0 && ahead < view.gap_next_m) {
        view.gap_next_m = ahead;
        view.next = RobotId{n.id};
      }
      if (l - ahead < view.gap_prev_m) {
        view.gap_prev_m = l - ahead;
        view.prev = RobotId{n.id};
      }
    }
    std::sort(near.begin(), near.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& e : near) view.on_curve.push_back(e.second);
    return view;
  }

  void report(control::ControlOutput& out, const curve::TrackedCurve& c, Vec2 p,
              const control::ControlInput& in) const {
    const double error = c.distance_m(p, in.t_s);
    out.diagnostics.push_back({"curve_error_m", error});
    if (in.t_s - joined_t_s_ >= p_.settle_time_s) out.diagnostics.push_back({"settled_curve_error_m", error});
    const double s0 = c.abscissaCcw_m(p, in.t_s);
    const double s1 = c.abscissaCcw_m(p + (in.point_velocity - c.frameVelocity(p)) * 1e-3, in.t_s);
    out.diagnostics.push_back({"curve_speed_m_s", c.arcCcw_m(s0, s1) / 1e-3});
  }

  Params p_;
  std::vector<std::string> names_;
  Vec2 center_;
  curve::CurveGains gains_;  // with the tolerance and the attraction cap
  RobotId self_{0};
  double joined_t_s_ = 0.0;
  std::vector<curve::TrackedCurve> curves_;
  std::unique_ptr<curve::AdmissionAgent> agent_;
  std::optional<Vec2> last_command_;
};

}  // namespace morepucks::controllers

MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::CurveTracking);
