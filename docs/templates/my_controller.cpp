// SPDX-License-Identifier: GPL-3.0-or-later
// Template for a new control function: copy it to controllers/<family>/<name>.cpp, rename the
// class and the registry name, and add the file to controllers/CMakeLists.txt.
//
// This example steers toward the centroid of the neighbours (cohesion), away from neighbours
// closer than a safety distance (separation), and aligns with the headings the neighbours
// broadcast (alignment through the emulated radio). It shows every part of the interface:
// declared parameters, per-robot state, reset(), step(), messages and diagnostics.
#include <cmath>

#include "morepucks/control/registry.hpp"
#include "morepucks/model/geometry.hpp"

namespace morepucks::controllers {

class MyController final : public control::ControlFunction {
 public:
  // 1. Declare the parameters once, in a plain struct: each line of fields() binds a member to its
  //    name, default, range, unit and one-line doc. The GUI form, the JSON validation and
  //    `morepucks-cli controllers` are generated from it.
  struct Params {
    double cohesion_gain_1_s;
    double separation_gain_m2_s;
    double safety_distance_m;
    double alignment_speed_m_s;
    double max_speed_m_s;
    void fields(control::ParamFields& f) {
      f.real(cohesion_gain_1_s, "cohesion_gain_1_s", 0.3, 0.0, 10.0, "1/s", "pull toward the neighbours' centroid");
      f.real(separation_gain_m2_s, "separation_gain_m2_s", 0.002, 0.0, 1.0, "m^2/s", "push from too-close neighbours");
      f.real(safety_distance_m, "safety_distance_m", 0.12, 0.0, 1.0, "m", "separation acts below this distance");
      f.real(alignment_speed_m_s, "alignment_speed_m_s", 0.03, 0.0, 0.5, "m/s", "speed along the mean heading");
      f.real(max_speed_m_s, "max_speed_m_s", 0.1, 0.0, 1.0, "m/s", "speed limit");
    }
  };

  // 2. Receive them typed; the framework has already checked types and ranges.
  explicit MyController(const Params& p) : p_(p) {}

  // 3. Declare name, family, a one-line summary (the parameters come from Params), which part of
  //    the world the function sees and what kind of command it returns.
  static control::ControllerDescription describe() {
    return {"my_controller", "examples", "Template: cohesion + separation + alignment from broadcast headings.",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  // 4. Clear per-robot state. Called before the first step and whenever a run restarts.
  void reset(const control::ResetContext& /*context*/) override { steps_ = 0; }

  // 5. One step: only the input, no clocks, no sleeping, no I/O. Deterministic.
  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 p = in.controlledPoint();  // the point a velocity command moves
    Vec2 u;
    if (!in.neighbours.empty()) {
      Vec2 c;
      for (const auto& n : in.neighbours) {
        const Vec2 q = in.controlledPoint(n.pose);
        c += q;
        const double d = std::max(distance(p, q), 1e-3);
        if (d < p_.safety_distance_m) {
          u += (p - q) * (p_.separation_gain_m2_s / (d * d * d));
        }
      }
      u += (c / static_cast<double>(in.neighbours.size()) - p) * p_.cohesion_gain_1_s;
    }
    // Headings broadcast by neighbours last step (topic 1).
    double sx = 0.0;
    double sy = 0.0;
    for (const auto& m : in.inbox) {
      if (m.topic == 1 && m.data.size() == 1) {
        sx += std::cos(m.data[0]);
        sy += std::sin(m.data[0]);
      }
    }
    if (sx != 0.0 || sy != 0.0) {
      u += headingVector(std::atan2(sy, sx)) * p_.alignment_speed_m_s;
    }
    const double speed = norm(u);
    if (speed > p_.max_speed_m_s) {
      u = u * (p_.max_speed_m_s / speed);
    }
    ++steps_;
    control::ControlOutput out;
    out.command = control::Command::velocity(u);
    out.outbox.push_back({std::nullopt, 1, {in.pose.theta_rad}});  // broadcast my heading
    out.diagnostics.push_back({"neighbours", static_cast<double>(in.neighbours.size())});
    return out;
  }

 private:
  Params p_;
  std::uint64_t steps_ = 0;
};

}  // namespace morepucks::controllers

// 6. One line registers it: it appears in `morepucks-cli controllers` and in the GUI.
MOREPUCKS_REGISTER_CONTROLLER(morepucks::controllers::MyController);
