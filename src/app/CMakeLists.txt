# SPDX-License-Identifier: GPL-3.0-or-later
# The experiment runtime: experiment files and their editor, the deterministic control loop with its safety gate,
# recording, the simulated-hardware world and the runtime that owns every runner.
add_library(morepucks_app STATIC
  experiment.cpp
  experiment_json.cpp
  experiment_editor.cpp
  control_loop.cpp
  recorder.cpp
  simulated_world.cpp
  runtime.cpp
  link_pool.cpp
  recording_source.cpp
  control_stage.cpp
  truth_comparison.cpp
  safety_watchdog.cpp
  vision_pipeline.cpp
  replay.cpp
  odometry_estimator.cpp
  pose_fusion.cpp
  odometry_calibration.cpp
  latency.cpp
  run_description.cpp
  scenario_editor.cpp
  edit_syntax.cpp)
add_library(morepucks::app ALIAS morepucks_app)
target_link_libraries(morepucks_app PUBLIC morepucks::vision morepucks::comm morepucks::sim morepucks::control
                      morepucks::log morepucks::settings opencv_videoio opencv_imgproc)

# The simulated arena's camera and marker colours, for scenarios run on the simulated arena.
file(READ ${PROJECT_SOURCE_DIR}/config/arenas/sim-arena-640.json MOREPUCKS_SIM_ARENA_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/arenas/sim-arena-640.json)
configure_file(embedded_arena.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_arena.hpp @ONLY)
target_include_directories(morepucks_app PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
