# SPDX-License-Identifier: GPL-3.0-or-later
# A shared library: plugins (controllers built against the installed SDK) use the same copy as the
# executables that load them.
add_library(morepucks_model SHARED
  angles.cpp
  geometry.cpp
  curves.cpp
  geometry_set.cpp
  arena.cpp
  epuck.cpp
  epuck_body.cpp
  json_reader.cpp
  error.cpp
  event.cpp
  rate_meter.cpp
  snapshot.cpp)
add_library(morepucks::model ALIAS morepucks_model)
set_target_properties(morepucks_model PROPERTIES EXPORT_NAME model)
target_include_directories(morepucks_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(morepucks_model PUBLIC cxx_std_17)
target_link_libraries(morepucks_model PUBLIC $<BUILD_INTERFACE:morepucks::settings> nlohmann_json::nlohmann_json
                                             fmt::fmt)
