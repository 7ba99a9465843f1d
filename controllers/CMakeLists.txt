# SPDX-License-Identifier: GPL-3.0-or-later
# Shipped control functions, one family per folder. An OBJECT library: every object file is linked
# into whatever links morepucks::controllers, so self-registration can never be dropped by the
# linker (tests/controllers checks that every expected name is registered).
add_library(morepucks_controllers OBJECT
  basic/stop.cpp
  basic/constant_wheel_speeds.cpp
  basic/go_to_goal.cpp
  consensus/consensus_rendezvous.cpp
  consensus/consensus_formation.cpp
  consensus/formation_shapes.cpp
  polygon/polygon_potentials.cpp
  polygon/shape_transform.cpp
  polygon/polygon_apf.cpp
  weighted/apf_formation.cpp
  weighted/broadcast.cpp
  weighted/edge_tension.cpp
  weighted/obstacle_points.cpp
  weighted/relabeling.cpp
  weighted/weighted_graph_formation.cpp
  connectivity/lambda2_estimator.cpp
  connectivity/connectivity_math.cpp
  connectivity/connectivity_term.cpp
  connectivity/connectivity_maintenance.cpp
  connectivity/connectivity_lagrangian.cpp
  curve/curve_admission.cpp
  curve/curve_law.cpp
  curve/curve_tracking.cpp)
add_library(morepucks::controllers ALIAS morepucks_controllers)
target_include_directories(morepucks_controllers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(morepucks_controllers PUBLIC morepucks::control morepucks::settings)
