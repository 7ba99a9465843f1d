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
  latency.cpp)
add_library(morepucks::app ALIAS morepucks_app)
target_link_libraries(morepucks_app PUBLIC morepucks::vision morepucks::comm morepucks::sim morepucks::control
                      morepucks::log morepucks::settings opencv_videoio opencv_imgproc)
