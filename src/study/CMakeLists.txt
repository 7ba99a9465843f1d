# SPDX-License-Identifier: GPL-3.0-or-later
add_library(morepucks_study STATIC
  study_spec.cpp
  run_record.cpp
  summary.cpp
  study.cpp
  plan.cpp
  plots.cpp
  experiment_runs.cpp)
add_library(morepucks::study ALIAS morepucks_study)
target_link_libraries(morepucks_study PUBLIC morepucks::sim morepucks::app)
