// SPDX-License-Identifier: GPL-3.0-or-later
#include "consensus/formation_shapes.hpp"

#include <cmath>

#include <fmt/format.h>

#include "morepucks/model/angles.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::controllers {

std::vector<Vec2> formationOffsets(const std::string& shape, std::size_t count, double radius_m, double spacing_m,
                                   double phase_rad, const std::vector<double>& custom_xy_m) {
  std::vector<Vec2> out;
  out.reserve(count);
  if (shape == "ring") {
    for (std::size_t k = 0; k < count; ++k) {
      const double a = phase_rad + kTwoPi * static_cast<double>(k) / static_cast<double>(count);
      out.push_back({radius_m * std::cos(a), radius_m * std::sin(a)});
    }
  } else if (shape == "line") {
    const double half = 0.5 * spacing_m * static_cast<double>(count > 0 ? count - 1 : 0);
    for (std::size_t k = 0; k < count; ++k) {
      out.push_back({spacing_m * static_cast<double>(k) - half, 0.0});
    }
  } else if (shape == "grid") {
    const auto cols = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(count))));
    const std::size_t rows = cols == 0 ? 0 : (count + cols - 1) / cols;
    for (std::size_t k = 0; k < count; ++k) {
      const double cx = static_cast<double>(k % cols) - 0.5 * static_cast<double>(cols - 1);
      const std::size_t row = k / cols;
      const double cy = static_cast<double>(row) - 0.5 * static_cast<double>(rows - 1);
      out.push_back({cx * spacing_m, cy * spacing_m});
    }
  } else if (shape == "custom") {
    if (custom_xy_m.size() != 2 * count) {
      throw ParameterError(
          fmt::format("formation shape \"custom\" needs {} values in offsets_m (x, y per robot), got {}", 2 * count,
                      custom_xy_m.size()));
    }
    for (std::size_t k = 0; k < count; ++k) {
      out.push_back({custom_xy_m[2 * k], custom_xy_m[2 * k + 1]});
    }
  } else {
    throw ParameterError(fmt::format("unknown formation shape \"{}\" (ring, line, grid, custom)", shape));
  }
  return out;
}

void FormationShapeParams::fields(control::ParamFields& f, const std::string& offsets_doc) {
  f.text(shape, "shape", "ring", {"ring", "line", "grid", "custom"}, "desired shape");
  f.real(radius_m, "radius_m", 0.3, 0.0, 5.0, "m", "ring radius");
  f.real(spacing_m, "spacing_m", 0.2, 0.0, 5.0, "m", "line/grid spacing");
  f.real(phase_rad, "phase_rad", 0.0, -10.0, 10.0, "rad", "angle of the first ring position");
  f.realList(offsets_m, "offsets_m", {}, 0, std::size_t{2} * 1000, -10.0, 10.0, "m", offsets_doc);
}

std::vector<Vec2> FormationShapeParams::places(std::size_t count) const {
  return formationOffsets(shape, count, radius_m, spacing_m, phase_rad, offsets_m);
}

void FormationDriftParams::velocityFields(control::ParamFields& f) {
  f.real(velocity_m_s.x, "drift_x_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, x");
  f.real(velocity_m_s.y, "drift_y_m_s", 0.0, -1.0, 1.0, "m/s", "common velocity of the formation, y");
}

void FormationDriftParams::fields(control::ParamFields& f) {
  velocityFields(f);
  f.real(start_s, "drift_start_s", 0.0, 0.0, 1e6, "s", "the common velocity applies from this time");
  f.real(end_s, "drift_end_s", 1e6, 0.0, 1e6, "s", "... until this time");
}

}  // namespace morepucks::controllers
