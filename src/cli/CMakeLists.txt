# SPDX-License-Identifier: GPL-3.0-or-later
# morepucks-cli: thin subcommands over the core. Each subcommand lives in its own cmd_*.cpp and is
# listed in commands.hpp / main.cpp.
set(MOREPUCKS_CLI_SOURCES main.cpp cli_common.cpp cmd_controllers.cpp cmd_simulate.cpp cmd_bench.cpp cmd_study.cpp)
foreach(extra cmd_track.cpp cmd_calibrate.cpp cmd_link.cpp cmd_emulate.cpp cmd_run.cpp cmd_replay.cpp cmd_edit.cpp
              cmd_calibrate_odometry.cpp)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${extra})
    list(APPEND MOREPUCKS_CLI_SOURCES ${extra})
    string(REPLACE ".cpp" "" stem ${extra})
    string(TOUPPER ${stem} STEM)
    list(APPEND MOREPUCKS_CLI_DEFINES MOREPUCKS_HAVE_${STEM}=1)
  endif()
endforeach()

# The default scenario is embedded so the main job runs with no file at hand.
file(READ ${PROJECT_SOURCE_DIR}/config/scenarios/rendezvous.json MOREPUCKS_DEFAULT_SCENARIO_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/scenarios/rendezvous.json)
configure_file(embedded_scenario.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_scenario.hpp @ONLY)

add_executable(morepucks_cli ${MOREPUCKS_CLI_SOURCES})
set_target_properties(morepucks_cli PROPERTIES OUTPUT_NAME morepucks-cli)
target_include_directories(morepucks_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(morepucks_cli PRIVATE ${MOREPUCKS_CLI_DEFINES}
                           MOREPUCKS_VERSION="${PROJECT_VERSION}")
target_link_libraries(morepucks_cli PRIVATE morepucks::core morepucks::controllers CLI11::CLI11 morepucks::settings)
