// SPDX-License-Identifier: GPL-3.0-or-later
// Which plot tab and series each number of a control step goes to: the declared mapping from a
// controller diagnostic's name to a plot, and the marks (targets, curve membership) the live view
// draws instead of plotting. Qt-free, so the mapping is tested on its own.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "morepucks/app/runtime.hpp"
#include "morepucks/model/types.hpp"

namespace morepucks::gui {

/// One point of one series of one plot tab.
struct PlotPoint {
  std::string plot;
  std::string series;
  double t_s = 0.0;
  double value = 0.0;
};

/// How a route matches a diagnostic's name.
enum class NameMatch { prefix, suffix, exact, contains_ignoring_case };

/// Diagnostics whose name matches `pattern` go to the plot tab `plot`; an empty `plot` is not
/// plotted (the live view draws it).
struct DiagnosticRoute {
  NameMatch match;
  std::string pattern;
  std::string plot;
};

/// What the live view draws from a control step rather than plotting it.
struct ViewMarks {
  std::map<int, Vec2> targets;  ///< robot -> (target_x_m, target_y_m), when it reports both
  std::map<int, int> curves;    ///< robot -> curve_index, when finite
  std::set<int> filtered;       ///< robots whose safety_filter_active is 1
};

class PlotRouter {
 public:
  /// The mapping, first match wins; a name no route matches goes to "diagnostics":
  /// prefix "target_" -> not plotted; contains "lambda" (any case) -> "group"; suffix "error_m"
  /// and exactly "distance_to_goal_m" -> "error".
  static const std::vector<DiagnosticRoute>& routes();
  /// The plot tab of a diagnostic ("" when it is not plotted).
  static std::string plotFor(const std::string& diagnostic);
  /// Every point of one control step: "group" gets λ2 of the weighted sensing graph, "commands"
  /// each robot's mean wheel speed in m/s, "tracking" each robot's tracking error in mm, and each
  /// diagnostic goes where plotFor() says, as "robot <id> <name>".
  static std::vector<PlotPoint> route(const app::ControlReport& report);
  /// The targets and curve memberships of one control step.
  static ViewMarks viewMarks(const app::ControlReport& report);
};

}  // namespace morepucks::gui
