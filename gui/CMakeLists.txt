# SPDX-License-Identifier: GPL-3.0-or-later
# The Qt 5 GUI. For now a placeholder window over the core (the real GUI is issue 6).
find_package(Qt5 5.15 REQUIRED COMPONENTS Widgets)
add_executable(morepucks_gui main.cpp)
set_target_properties(morepucks_gui PROPERTIES OUTPUT_NAME morepucks AUTOMOC ON)
target_link_libraries(morepucks_gui PRIVATE morepucks::core morepucks::controllers Qt5::Widgets morepucks::settings)
