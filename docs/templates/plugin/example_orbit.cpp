// SPDX-License-Identifier: GPL-3.0-or-later
// Example controller plugin: each robot orbits a centre point on a circle, counter-clockwise.
// Built out of tree against the installed SDK (see CMakeLists.txt next to this file).
#include <algorithm>
#include <cmath>

#include "morepucks/control/plugin.hpp"
#include "morepucks/model/types.hpp"

namespace example {

using namespace morepucks;

class ExampleOrbit final : public control::ControlFunction {
 public:
  // The parameters, declared once: each line binds a member to its name, default, range, unit and
  // doc. `controllers --json`, the GUI form and the JSON validation come from this; the values
  // arrive typed and checked.
  struct Params {
    double centre_x_m, centre_y_m, radius_m, speed_m_s, radial_gain_1_s;
    void fields(control::ParamFields& f) {
      f.real(centre_x_m, "centre_x_m", 1.0, 0.0, 2.0, "m", "x of the centre");
      f.real(centre_y_m, "centre_y_m", 0.75, 0.0, 1.5, "m", "y of the centre");
      f.real(radius_m, "radius_m", 0.4, 0.05, 0.7, "m", "radius of the circle");
      f.real(speed_m_s, "speed_m_s", 0.05, 0.0, 0.12, "m/s", "speed along the circle");
      f.real(radial_gain_1_s, "radial_gain_1_s", 1.0, 0.0, 10.0, "1/s", "pull onto the circle");
    }
  };

  explicit ExampleOrbit(const Params& p)
      : centre_{p.centre_x_m, p.centre_y_m},
        radius_m_(p.radius_m),
        speed_m_s_(p.speed_m_s),
        gain_1_s_(p.radial_gain_1_s) {}

  static control::ControllerDescription describe() {
    return {"example_orbit", "examples", "Orbits a centre point counter-clockwise at a set radius (example plugin).",
            control::ViewScope::neighbourhood, control::CommandKind::velocity};
  }

  // One step: a velocity for the controlled point, tangent to the circle plus a radial correction.
  control::ControlOutput step(const control::ControlInput& in) override {
    const Vec2 r = in.controlledPoint() - centre_;
    const double d = std::max(norm(r), 1e-6);
    const Vec2 outward = r / d;
    const Vec2 tangent{-outward.y, outward.x};
    Vec2 v = tangent * speed_m_s_ + outward * (gain_1_s_ * (radius_m_ - d));
    const double max_m_s = 0.12;
    if (norm(v) > max_m_s) {
      v = v * (max_m_s / norm(v));
    }
    control::ControlOutput out;
    out.command = control::Command::velocity(v);
    out.diagnostics.push_back({"radius_error_m", d - radius_m_});
    return out;
  }

 private:
  Vec2 centre_;
  double radius_m_;
  double speed_m_s_;
  double gain_1_s_;
};

}  // namespace example

// The plugin's entry points: list every controller class of the plugin here, once.
MOREPUCKS_CONTROLLER_PLUGIN(example::ExampleOrbit);
