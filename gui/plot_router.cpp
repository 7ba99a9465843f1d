// SPDX-License-Identifier: GPL-3.0-or-later
// PlotRouter: the declared diagnostic-to-plot mapping and the points of a control step.
#include "plot_router.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>

#include <fmt/format.h>

namespace morepucks::gui {

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool matches(const DiagnosticRoute& route, const std::string& name) {
  switch (route.match) {
    case NameMatch::prefix: return name.rfind(route.pattern, 0) == 0;
    case NameMatch::suffix: return endsWith(name, route.pattern);
    case NameMatch::exact: return name == route.pattern;
    case NameMatch::contains_ignoring_case: return lower(name).find(lower(route.pattern)) != std::string::npos;
  }
  return false;
}

}  // namespace

const std::vector<DiagnosticRoute>& PlotRouter::routes() {
  static const std::vector<DiagnosticRoute> kRoutes{
      {NameMatch::prefix, "target_", ""},  // positions: drawn in the live view
      {NameMatch::contains_ignoring_case, "lambda", "group"},
      {NameMatch::suffix, "error_m", "error"},
      {NameMatch::exact, "distance_to_goal_m", "error"},
  };
  return kRoutes;
}

std::string PlotRouter::plotFor(const std::string& diagnostic) {
  for (const auto& route : routes()) {
    if (matches(route, diagnostic)) {
      return route.plot;
    }
  }
  return "diagnostics";
}

std::vector<PlotPoint> PlotRouter::route(const app::ControlReport& report) {
  std::vector<PlotPoint> out;
  const double t = toSeconds(report.tick.stamp);
  if (report.tick.lambda2_true) {
    out.push_back({"group", "λ2 true (weighted sensing graph)", t, *report.tick.lambda2_true});
  }
  for (const auto& c : report.tick.commands) {
    const std::string robot = fmt::format("robot {}", c.id.value);
    out.push_back({"commands", robot, t, c.forward_m_s});
    for (const auto& d : c.diagnostics) {
      std::string plot = plotFor(d.name);
      if (!plot.empty()) {
        out.push_back({std::move(plot), robot + " " + d.name, t, d.value});
      }
    }
  }
  for (const auto& [id, err] : report.position_error_m) {
    out.push_back({"tracking", fmt::format("robot {}", id.value), t, err * 1000.0});
  }
  return out;
}

ViewMarks PlotRouter::viewMarks(const app::ControlReport& report) {
  ViewMarks marks;
  for (const auto& c : report.tick.commands) {
    std::optional<double> x;
    std::optional<double> y;
    for (const auto& d : c.diagnostics) {
      if (d.name == "target_x_m") {
        x = d.value;
      }
      if (d.name == "target_y_m") {
        y = d.value;
      }
      if (d.name == "curve_index" && std::isfinite(d.value)) {
        marks.curves[c.id.value] = static_cast<int>(d.value);
      }
      if (d.name == "safety_filter_active" && d.value >= 0.5) {
        marks.filtered.insert(c.id.value);
      }
    }
    if (x && y) {
      marks.targets[c.id.value] = {*x, *y};
    }
  }
  return marks;
}

}  // namespace morepucks::gui
