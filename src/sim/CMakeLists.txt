# SPDX-License-Identifier: GPL-3.0-or-later
add_library(morepucks_sim STATIC
  proximity.cpp
  robot_models.cpp
  channel.cpp
  spatial_grid.cpp
  scenario.cpp
  simulator.cpp
  sim_runner.cpp
  group_diagnostics.cpp
  group_graph.cpp
  worker_pool.cpp
  closest_approach.cpp
  benchmark_scenarios.cpp)
add_library(morepucks::sim ALIAS morepucks_sim)
target_link_libraries(morepucks_sim PUBLIC morepucks::control morepucks::log PRIVATE Spectra::Spectra Threads::Threads)
