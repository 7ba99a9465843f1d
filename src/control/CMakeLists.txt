# SPDX-License-Identifier: GPL-3.0-or-later
# A shared library: it holds the one controller registry that executables and the plugins they load
# share (docs/architecture.md, "Controller plugins").
add_library(morepucks_control SHARED
  parameters.cpp
  param_fields.cpp
  registry.cpp
  controller_block.cpp
  plugin_loader.cpp
  conformance.cpp
  feedback_linearization.cpp
  graph.cpp
  control_step.cpp
  robot_model.cpp
  command_adapter.cpp
  velocity_estimator.cpp
  robot_control.cpp
  half_plane_qp.cpp
  safety_filter.cpp)
add_library(morepucks::control ALIAS morepucks_control)
set_target_properties(morepucks_control PROPERTIES EXPORT_NAME control)
target_link_libraries(morepucks_control PUBLIC morepucks::model Eigen3::Eigen PRIVATE ${CMAKE_DL_LIBS})
