// SPDX-License-Identifier: GPL-3.0-or-later
// PlotRouter: the declared mapping of diagnostics to plot tabs, and the points and view marks of a
// control step built by hand (no window, no runtime).
#include <cmath>

#include <gtest/gtest.h>

#include "morepucks/model/epuck.hpp"

#include "plot_router.hpp"

namespace morepucks::gui {
namespace {

app::RobotCommand command(int id, double left, double right, std::vector<control::Diagnostic> diagnostics) {
  app::RobotCommand c;
  c.id = RobotId{id};
  c.wheels.left_steps_s = left;
  c.wheels.right_steps_s = right;
  c.forward_m_s = 0.5 * (left + right) * EpuckGeometry{}.metresPerStep();  // as the control loop sets it
  c.diagnostics = std::move(diagnostics);
  return c;
}

TEST(PlotRouter, DiagnosticsGoToTheirDeclaredPlot) {
  EXPECT_EQ(PlotRouter::plotFor("formation_error_m"), "error");
  EXPECT_EQ(PlotRouter::plotFor("curve_error_m"), "error");
  EXPECT_EQ(PlotRouter::plotFor("distance_to_goal_m"), "error");
  EXPECT_EQ(PlotRouter::plotFor("distance_to_goal"), "diagnostics") << "exact name only";
  EXPECT_EQ(PlotRouter::plotFor("lambda2_estimate"), "group");
  EXPECT_EQ(PlotRouter::plotFor("Lambda2"), "group") << "any case";
  EXPECT_EQ(PlotRouter::plotFor("lambda_error_m"), "group") << "first match wins";
  EXPECT_EQ(PlotRouter::plotFor("target_x_m"), "") << "positions are drawn, not plotted";
  EXPECT_EQ(PlotRouter::plotFor("target_error_m"), "") << "the target_ prefix comes first";
  EXPECT_EQ(PlotRouter::plotFor("curve_index"), "diagnostics");
  EXPECT_EQ(PlotRouter::plotFor("error_m_total"), "diagnostics") << "a suffix, not a substring";
  ASSERT_EQ(PlotRouter::routes().size(), 4U);
  EXPECT_EQ(PlotRouter::routes().front().pattern, "target_");
}

TEST(PlotRouter, AControlStepGivesEveryPlotItsPoints) {
  app::ControlReport r;
  r.tick.stamp = fromSeconds(2.5);
  r.tick.lambda2_true = 0.75;
  r.tick.commands.push_back(command(1, 100, 300, {{"target_x_m", 1.0}, {"target_y_m", 0.5}, {"gain", 2.0}}));
  r.tick.commands.push_back(command(3, -50, -50, {{"formation_error_m", 0.125}}));
  r.position_error_m[RobotId{3}] = 0.004;
  const std::vector<PlotPoint> points = PlotRouter::route(r);
  const double m_per_step = EpuckGeometry{}.metresPerStep();
  const std::vector<PlotPoint> expected{
      {"group", "λ2 true (weighted sensing graph)", 2.5, 0.75},
      {"commands", "robot 1", 2.5, 200 * m_per_step},
      {"diagnostics", "robot 1 gain", 2.5, 2.0},
      {"commands", "robot 3", 2.5, -50 * m_per_step},
      {"error", "robot 3 formation_error_m", 2.5, 0.125},
      {"tracking", "robot 3", 2.5, 4.0},
  };
  ASSERT_EQ(points.size(), expected.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(points[i].plot, expected[i].plot) << i;
    EXPECT_EQ(points[i].series, expected[i].series) << i;
    EXPECT_DOUBLE_EQ(points[i].t_s, expected[i].t_s) << i;
    EXPECT_DOUBLE_EQ(points[i].value, expected[i].value) << i;
  }
}

TEST(PlotRouter, TargetsAndCurvesAreMarksForTheView) {
  app::ControlReport r;
  r.tick.commands.push_back(command(1, 0, 0, {{"target_x_m", 1.0}, {"target_y_m", 0.5}, {"curve_index", 2.0}}));
  r.tick.commands.push_back(command(2, 0, 0, {{"target_x_m", 1.0}, {"curve_index", std::nan("")}}));
  const ViewMarks marks = PlotRouter::viewMarks(r);
  ASSERT_EQ(marks.targets.size(), 1U) << "robot 2 has no target_y_m";
  EXPECT_EQ(marks.targets.at(1).x, 1.0);
  EXPECT_EQ(marks.targets.at(1).y, 0.5);
  ASSERT_EQ(marks.curves.size(), 1U) << "a NaN curve index is no membership";
  EXPECT_EQ(marks.curves.at(1), 2);
}

TEST(PlotRouter, TheRobotsTheSafetyFilterChangedAreMarked) {
  app::ControlReport r;
  r.tick.commands.push_back(command(1, 0, 0, {{"safety_filter_active", 1.0}, {"safety_filter_deviation_m_s", 0.04}}));
  r.tick.commands.push_back(command(2, 0, 0, {{"safety_filter_active", 0.0}}));
  r.tick.commands.push_back(command(3, 0, 0, {}));
  EXPECT_EQ(PlotRouter::viewMarks(r).filtered, std::set<int>{1});
}

}  // namespace
}  // namespace morepucks::gui
