# SPDX-License-Identifier: GPL-3.0-or-later
add_library(morepucks_control STATIC
  parameters.cpp
  param_fields.cpp
  registry.cpp
  feedback_linearization.cpp
  graph.cpp
  control_step.cpp
  robot_model.cpp
  command_adapter.cpp
  velocity_estimator.cpp
  robot_control.cpp)
add_library(morepucks::control ALIAS morepucks_control)
target_link_libraries(morepucks_control PUBLIC morepucks::model Eigen3::Eigen)
