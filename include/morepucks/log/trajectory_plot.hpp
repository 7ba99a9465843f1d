// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <string>
#include <vector>

#include "morepucks/model/arena.hpp"
#include "morepucks/model/geometry_set.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::log {

struct TrajectorySeries {
  RobotId id;
  std::string name;
  std::vector<Pose2D> poses;  ///< in time order
};

/// Renders the arena (walls, obstacles, a 0.25 m grid with labelled axes), the shared geometry
/// (thin dashed outlines of closed curves and polygons, small crosses for point sets, each labelled
/// with its name) and every robot's path (start: hollow circle, end: filled arrow along the
/// heading) to a PNG file. @throws IoError
void writeTrajectoryPlot(const std::string& path, const Arena& arena, const GeometrySet& geometry,
                         const std::vector<TrajectorySeries>& series, const std::string& title, int width_px = 1000);
/// The same without shared geometry.
void writeTrajectoryPlot(const std::string& path, const Arena& arena, const std::vector<TrajectorySeries>& series,
                         const std::string& title, int width_px = 1000);

}  // namespace morepucks::log
