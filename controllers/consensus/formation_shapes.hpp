// SPDX-License-Identifier: GPL-3.0-or-later
// Formation shapes: the desired places of a formation and the parameter groups every formation law
// declares for them (the shape, and the common velocity of the formation).
#pragma once

#include <string>
#include <vector>

#include "morepucks/control/param_fields.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::controllers {

/// Desired positions relative to the formation centre, one per robot rank (robots sorted by id).
///   "ring":   count points on a circle of radius_m, the first at phase_rad
///   "line":   count points along x, spacing_m apart, centred
///   "grid":   rows of ceil(sqrt(count)) points, spacing_m apart, centred
///   "custom": the pairs (x0, y0, x1, y1, ...) of `custom_xy_m` (needs 2 * count values)
/// @throws ParameterError for an unknown shape or a custom list of the wrong length.
std::vector<Vec2> formationOffsets(const std::string& shape, std::size_t count, double radius_m, double spacing_m,
                                   double phase_rad, const std::vector<double>& custom_xy_m);

/// The shape parameters of a formation law: shape, radius_m, spacing_m, phase_rad, offsets_m.
struct FormationShapeParams {
  /// The doc of offsets_m unless a law says what it makes of the custom places.
  static constexpr const char* kOffsetsByRank = "custom shape: x0, y0, x1, y1, ... by robot rank (robots sorted by id)";

  std::string shape;
  double radius_m;
  double spacing_m;
  double phase_rad;
  std::vector<double> offsets_m;

  void fields(control::ParamFields& f, const std::string& offsets_doc = kOffsetsByRank);
  /// formationOffsets() of these parameters for `count` robots.
  std::vector<Vec2> places(std::size_t count) const;
};

/// The common velocity of a formation (drift_x_m_s, drift_y_m_s), applied over [start_s, end_s).
struct FormationDriftParams {
  Vec2 velocity_m_s;
  double start_s = 0.0;
  double end_s = 1e6;

  /// The velocity and its time window (drift_start_s, drift_end_s).
  void fields(control::ParamFields& f);
  /// The velocity alone: it then applies at all times.
  void velocityFields(control::ParamFields& f);
  bool activeAt(double t_s) const { return t_s >= start_s && t_s < end_s; }
};

}  // namespace morepucks::controllers
