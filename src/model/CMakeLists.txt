# SPDX-License-Identifier: GPL-3.0-or-later
add_library(morepucks_model STATIC
  angles.cpp
  geometry.cpp
  curves.cpp
  geometry_set.cpp
  arena.cpp
  epuck.cpp
  json_reader.cpp
  error.cpp
  event.cpp)
add_library(morepucks::model ALIAS morepucks_model)
target_include_directories(morepucks_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(morepucks_model PUBLIC morepucks::settings nlohmann_json::nlohmann_json fmt::fmt)
