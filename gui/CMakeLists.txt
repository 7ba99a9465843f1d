# SPDX-License-Identifier: GPL-3.0-or-later
# The Qt 5 GUI: a thin presentation layer over morepucks::app::Runtime.
find_package(Qt5 5.15 REQUIRED COMPONENTS Widgets Charts)
add_library(morepucks_gui_lib STATIC
  main_window.cpp main_window.hpp main_window_ui.cpp main_window_setup.cpp main_window_calibration.cpp
  main_window_ticks.cpp
  plot_router.cpp plot_router.hpp
  launch.cpp launch.hpp
  arena_view.cpp arena_view.hpp
  param_form.cpp param_form.hpp
  robot_panel.cpp robot_panel.hpp
  config_paths.cpp config_paths.hpp
  plugin_settings.cpp plugin_settings.hpp
  plot_panel.cpp plot_panel.hpp
  camera_dialog.cpp camera_dialog.hpp
  studies_window.cpp studies_window.hpp
  exit_guard.cpp exit_guard.hpp)
set_target_properties(morepucks_gui_lib PROPERTIES AUTOMOC ON)
target_include_directories(morepucks_gui_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Installed, the shipped config/ is found relative to the executable (cmake/MorePucksInstall.cmake).
file(RELATIVE_PATH bin_to_config ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/morepucks/config)
target_compile_definitions(morepucks_gui_lib PRIVATE MOREPUCKS_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
                           MOREPUCKS_INSTALLED_CONFIG_DIR="${bin_to_config}")
target_link_libraries(morepucks_gui_lib PUBLIC morepucks::app morepucks::study morepucks::settings Qt5::Widgets Qt5::Charts)

add_executable(morepucks_gui main.cpp)
set_target_properties(morepucks_gui PROPERTIES OUTPUT_NAME morepucks)
target_link_libraries(morepucks_gui PRIVATE morepucks_gui_lib morepucks::controllers)

# The GUI harness (screenshots for the docs and the demo test, event-loop stall measurements for
# docs/benchmarks.md): a tool, not installed.
add_executable(morepucks_gui_probe tools/gui_probe.cpp)
set_target_properties(morepucks_gui_probe PROPERTIES OUTPUT_NAME morepucks-gui-probe)
target_link_libraries(morepucks_gui_probe PRIVATE morepucks_gui_lib morepucks::controllers)
